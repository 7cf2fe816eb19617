#include "pipeline/synth/isosurface.h"

#include <cmath>
#include <map>

#include <gtest/gtest.h>

#include "pipeline/geometry/unique_edges.h"

namespace posetransfer::pipeline::synth {
namespace {

// Every edge of a closed, manifold triangle mesh borders exactly two faces.
bool IsClosedManifold(const Mesh& m) {
  std::map<std::pair<int, int>, int> count;
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const int a = m.F(f, c), b = m.F(f, (c + 1) % 3);
      ++count[{std::min(a, b), std::max(a, b)}];
    }
  }
  for (const auto& [edge, n] : count) {
    if (n != 2) return false;
  }
  return true;
}

double SignedVolume(const Mesh& m) {
  double v = 0;
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    const Eigen::Vector3d a = m.V.row(m.F(f, 0)).cast<double>();
    const Eigen::Vector3d b = m.V.row(m.F(f, 1)).cast<double>();
    const Eigen::Vector3d c = m.V.row(m.F(f, 2)).cast<double>();
    v += a.dot(b.cross(c)) / 6.0;
  }
  return v;
}

Mesh Sphere(double radius, double spacing) {
  return ExtractIsosurface([&](const Eigen::Vector3d& p) { return p.norm() - radius; },
                           Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-1.3 * radius),
                                               Eigen::Vector3d::Constant(1.3 * radius)),
                           spacing);
}

TEST(Isosurface, SphereIsClosedOutwardAndOnTheSurface) {
  const Mesh m = Sphere(0.5, 0.03);
  ASSERT_GT(m.num_faces(), 500);
  EXPECT_TRUE(IsClosedManifold(m));
  EXPECT_NEAR(SignedVolume(m), 4.0 / 3.0 * M_PI * 0.125, 0.02 * 4.0 / 3.0 * M_PI * 0.125);
  const Eigen::ArrayXf r = m.V.rowwise().norm().array();
  EXPECT_LT((r - 0.5f).abs().maxCoeff(), 0.03f);
  EXPECT_EQ(m.num_vertices() - UniqueEdges(m.F).rows() + m.num_faces(), 2);
}

TEST(Isosurface, SimplifyReachesTheBudgetAndKeepsTheShape) {
  const Mesh dense = Sphere(0.5, 0.02);
  const Mesh m = SimplifyMesh(dense, 800, 3);
  EXPECT_NEAR(static_cast<double>(m.num_vertices()), 800.0, 20.0);
  EXPECT_TRUE(m.Validate().ok());
  EXPECT_TRUE(IsClosedManifold(m));
  EXPECT_GT(SignedVolume(m), 0.9 * SignedVolume(dense));
  // Shuffled order differs between seeds, the shape does not.
  const Mesh other = SimplifyMesh(dense, 800, 4);
  EXPECT_EQ(other.num_vertices(), m.num_vertices());
  EXPECT_NE(other.V, m.V);
}

}  // namespace
}  // namespace posetransfer::pipeline::synth
