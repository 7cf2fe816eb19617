#include "pipeline/geometry/kd_tree.h"

#include <algorithm>
#include <limits>
#include <numeric>
#include <random>
#include <vector>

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

// The k nearest are a brute-force sort by (distance, index), ties (here duplicates and a
// grid's equal spacings) included.
TEST(KdTree, KNearestMatchesBruteForceOrder) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int n : {1, 5, 300}) {
    Vertices P(n, 3);
    for (int i = 0; i < n; ++i) P.row(i) << u(rng), u(rng), 0.2f * u(rng);
    for (int i = 4; i < n; i += 7) P.row(i) = P.row(i - 4);              // duplicates
    for (int i = 5; i < n; i += 11) P.row(i) << (i % 5) * 0.25f, 0, 0;  // a grid
    const KdTree tree(P);
    for (int q = 0; q < 100; ++q) {
      const Eigen::Vector3f x = q % 3 == 0 ? Eigen::Vector3f(P.row(q % n).transpose())
                                           : Eigen::Vector3f(u(rng), u(rng), u(rng));
      std::vector<int> order(static_cast<size_t>(n));
      std::iota(order.begin(), order.end(), 0);
      const auto d2 = [&](int i) { return (P.row(i).transpose() - x).cast<double>().squaredNorm(); };
      std::sort(order.begin(), order.end(), [&](int a, int b) {
        return d2(a) < d2(b) || (d2(a) == d2(b) && a < b);
      });
      for (int k : {1, 4, 17}) {
        std::vector<KdTree::Neighbor> found(3);  // replaced
        tree.KNearest(x, k, &found);
        ASSERT_EQ(found.size(), static_cast<size_t>(std::min(k, n)));
        for (size_t j = 0; j < found.size(); ++j) {
          EXPECT_EQ(found[j].index, order[j]) << "n " << n << " k " << k << " rank " << j;
          EXPECT_DOUBLE_EQ(found[j].squared_distance, d2(order[j]));
        }
      }
    }
  }
  std::vector<KdTree::Neighbor> none(2);
  KdTree(Vertices::Zero(3, 3)).KNearest(Eigen::Vector3f::Zero(), 0, &none);
  EXPECT_TRUE(none.empty());
}

}  // namespace
}  // namespace posetransfer::pipeline
