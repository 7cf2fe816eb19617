#include "pipeline/geometry/surface_samples.h"

#include <gtest/gtest.h>

#include "tests/testing/test_meshes.h"

namespace posetransfer::pipeline {
namespace {

// Two triangles of areas 1 and 3 in the z = 0 plane, far apart.
Mesh TwoTriangles() {
  Mesh mesh;
  mesh.V.resize(6, 3);
  mesh.V << 0, 0, 0, 1, 0, 0, 0, 2, 0,   // area 1
      10, 0, 0, 13, 0, 0, 10, 2, 0;      // area 3
  mesh.F.resize(2, 3);
  mesh.F << 0, 1, 2, 3, 4, 5;
  return mesh;
}

TEST(SurfaceSamples, FollowAreaNotVertexCount) {
  const Mesh mesh = TwoTriangles();
  const std::vector<SurfacePoint> points = SampleSurface(mesh, 400, 7);
  ASSERT_EQ(points.size(), 400u);
  int in_large = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    const SurfacePoint& p = points[i];
    EXPECT_GE(p.b1, 0);
    EXPECT_GE(p.b2, 0);
    EXPECT_LE(p.b1 + p.b2, 1.0f + 1e-6f);
    if (i > 0) EXPECT_GE(p.face, points[i - 1].face);  // stratified: in triangle order
    in_large += p.face == 1;
  }
  EXPECT_EQ(in_large, 300);  // stratified: exactly the area share
  const Vertices at = SurfacePositions(mesh.V, mesh.F, points);
  for (Eigen::Index i = 0; i < at.rows(); ++i) {
    EXPECT_FLOAT_EQ(at(i, 2), 0);
    const bool large = points[static_cast<size_t>(i)].face == 1;
    const float x = at(i, 0) - (large ? 10 : 0), y = at(i, 1);
    EXPECT_GE(x, -1e-5f);
    EXPECT_GE(y, -1e-5f);
    EXPECT_LE(x / (large ? 3 : 1) + y / 2, 1 + 1e-5f);  // inside its triangle
  }
}

TEST(SurfaceSamples, MoveWithTheMeshAndRepeatForOneSeed) {
  const Mesh sphere = testing::Icosphere(2);
  const std::vector<SurfacePoint> a = SampleSurface(sphere, 256, 3);
  const std::vector<SurfacePoint> b = SampleSurface(sphere, 256, 3);
  const std::vector<SurfacePoint> c = SampleSurface(sphere, 256, 4);
  ASSERT_EQ(a.size(), 256u);
  EXPECT_TRUE(SurfacePositions(sphere.V, sphere.F, a).isApprox(SurfacePositions(sphere.V, sphere.F, b)));
  EXPECT_FALSE(SurfacePositions(sphere.V, sphere.F, a).isApprox(SurfacePositions(sphere.V, sphere.F, c)));
  // Another pose of the same mesh (here shifted and stretched) carries the same points.
  Vertices moved = sphere.V;
  moved.col(0) = moved.col(0) * 2.0f;
  moved.col(1).array() += 5.0f;
  Vertices expected = SurfacePositions(sphere.V, sphere.F, a);
  expected.col(0) = expected.col(0) * 2.0f;
  expected.col(1).array() += 5.0f;
  EXPECT_TRUE(SurfacePositions(moved, sphere.F, a).isApprox(expected, 1e-5f));
  // Points of a unit sphere's triangles lie just inside it.
  const Vertices on = SurfaceSamples(sphere, 512);
  EXPECT_EQ(on.rows(), 512);
  EXPECT_LE(on.rowwise().norm().maxCoeff(), 1.0f + 1e-5f);
  EXPECT_GT(on.rowwise().norm().minCoeff(), 0.9f);
}

TEST(SurfaceSamples, MeshesWithoutAreaGiveTheirVertices) {
  Mesh cloud = TwoTriangles();
  cloud.F.resize(0, 3);
  EXPECT_TRUE(SampleSurface(cloud, 10, 1).empty());
  EXPECT_TRUE(SurfaceSamples(cloud, 10).isApprox(cloud.V));
  Mesh flat = TwoTriangles();
  flat.F << 0, 0, 1, 3, 3, 4;  // collapsed triangles
  EXPECT_TRUE(SurfaceSamples(flat, 10).isApprox(flat.V));
}

}  // namespace
}  // namespace posetransfer::pipeline
