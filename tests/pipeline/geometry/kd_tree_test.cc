#include "pipeline/geometry/kd_tree.h"

#include <limits>
#include <random>

#include <gtest/gtest.h>

namespace posetransfer::pipeline {
namespace {

TEST(KdTree, NearestMatchesBruteForce) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int n : {1, 2, 17, 1000}) {
    Vertices P(n, 3);
    for (int i = 0; i < n; ++i) P.row(i) << u(rng), 0.1f * u(rng), 3.0f * u(rng);
    if (n > 4) P.row(3) = P.row(1);  // duplicates
    const KdTree tree(P);
    for (int q = 0; q < 300; ++q) {
      const Eigen::Vector3f x(2 * u(rng), u(rng), 4 * u(rng));
      double best = std::numeric_limits<double>::infinity();
      for (int i = 0; i < n; ++i) {
        best = std::min(best, (P.row(i).transpose() - x).cast<double>().squaredNorm());
      }
      const KdTree::Neighbor found = tree.Nearest(x);
      EXPECT_DOUBLE_EQ(found.squared_distance, best);
      EXPECT_DOUBLE_EQ((P.row(found.index).transpose() - x).cast<double>().squaredNorm(),
                       best);
    }
  }
}

}  // namespace
}  // namespace posetransfer::pipeline
