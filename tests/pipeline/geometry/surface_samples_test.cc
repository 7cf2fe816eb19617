#include "pipeline/geometry/surface_samples.h"

#include <algorithm>
#include <numeric>
#include <random>
#include <utility>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "pipeline/codec/mesh_file.h"
#include "tests/testing/status_matchers.h"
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
  const std::vector<SurfacePoint> points = SampleSurface(mesh.V, mesh.F, 400, 7);
  ASSERT_EQ(points.size(), 400u);
  int in_large = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    const SurfacePoint& p = points[i];
    EXPECT_GE(p.b1, 0);
    EXPECT_GE(p.b2, 0);
    EXPECT_LE(p.b1 + p.b2, 1.0f + 1e-6f);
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
  const std::vector<SurfacePoint> a = SampleSurface(sphere.V, sphere.F, 256, 3);
  const std::vector<SurfacePoint> b = SampleSurface(sphere.V, sphere.F, 256, 3);
  const std::vector<SurfacePoint> c = SampleSurface(sphere.V, sphere.F, 256, 4);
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
  const Vertices on = SurfaceSamples(sphere.V, sphere.F, 512);
  EXPECT_EQ(on.rows(), 512);
  EXPECT_LE(on.rowwise().norm().maxCoeff(), 1.0f + 1e-5f);
  EXPECT_GT(on.rowwise().norm().minCoeff(), 0.9f);
}

TEST(SurfaceSamples, MeshesWithoutAreaGiveTheirVertices) {
  Mesh cloud = TwoTriangles();
  cloud.F.resize(0, 3);
  EXPECT_TRUE(SampleSurface(cloud.V, cloud.F, 10, 1).empty());
  EXPECT_TRUE(SurfaceSamples(cloud.V, cloud.F, 10).isApprox(cloud.V));
  Mesh flat = TwoTriangles();
  flat.F << 0, 0, 1, 3, 3, 4;  // collapsed triangles
  EXPECT_TRUE(SurfaceSamples(flat.V, flat.F, 10).isApprox(flat.V));
}

// A real character: 3,000-odd vertices, left-right symmetric, +Y up.
Mesh RealCharacter() {
  absl::StatusOr<AttributedMesh> read = ReadMeshFile(testing::RealDevPath("19_src.obj"));
  EXPECT_TRUE(read.ok()) << read.status();
  return read.ok() ? read->mesh : Mesh();
}

// Largest distance between the i-th rows of a and b.
float LargestRowDistance(const Vertices& a, const Vertices& b) {
  return (a - b).rowwise().norm().maxCoeff();
}

// One OrderSurface serves every sampling of a mesh: the same points as each sampling on
// its own, for any count and reading.
TEST(SurfaceSamples, ASharedOrderGivesTheSamePoints) {
  const Mesh mesh = RealCharacter();
  const SurfaceOrder order = OrderSurface(mesh.V, mesh.F);
  ASSERT_EQ(order.faces.size(), order.cumulative.size());
  ASSERT_GT(order.faces.size(), 1000u);
  EXPECT_TRUE(std::is_sorted(order.cumulative.begin(), order.cumulative.end()));
  for (const auto [count, reading] : {std::pair{1024, 0}, {1024, 1}, {4096, 0}}) {
    const Vertices alone = SurfaceSamples(mesh.V, mesh.F, count, reading);
    const Vertices shared = SurfaceSamples(mesh.V, mesh.F, order, count, reading);
    ASSERT_EQ(alone.rows(), count);
    EXPECT_TRUE(alone == shared) << count << " " << reading;
  }
  Mesh cloud = TwoTriangles();
  cloud.F.resize(0, 3);
  EXPECT_TRUE(OrderSurface(cloud.V, cloud.F).faces.empty());
  EXPECT_TRUE(SurfaceSamples(cloud.V, cloud.F, OrderSurface(cloud.V, cloud.F), 10).isApprox(cloud.V));
}

// What Edgebreaker coding does to a mesh: vertices renumbered, faces reordered and each
// face's corners rotated (winding kept).
TEST(SurfaceSamples, VertexFaceAndCornerOrderDoNotMatter) {
  const Mesh mesh = RealCharacter();
  ASSERT_GT(mesh.num_faces(), 1000);
  Mesh reordered = testing::Shuffled(mesh, 11);
  std::mt19937 rng(5);
  std::vector<int> faces(static_cast<size_t>(mesh.num_faces()));
  std::iota(faces.begin(), faces.end(), 0);
  std::shuffle(faces.begin(), faces.end(), rng);
  Faces F(mesh.num_faces(), 3);
  for (Eigen::Index i = 0; i < F.rows(); ++i) {
    const int turn = static_cast<int>(rng() % 3);
    for (int c = 0; c < 3; ++c) F(i, c) = reordered.F(faces[static_cast<size_t>(i)], (c + turn) % 3);
  }
  reordered.F = F;
  const Vertices a = SurfaceSamples(mesh.V, mesh.F, 1024);
  const Vertices b = SurfaceSamples(reordered.V, reordered.F, 1024);
  ASSERT_EQ(a.rows(), 1024);
  ASSERT_EQ(b.rows(), 1024);
  EXPECT_LT(LargestRowDistance(a, b), 1e-5f);
}

// The points turn with the character about +Y (up to rounding at a few bin edges), and
// the character's left and right halves are sampled alike (no order decides for a tie).
TEST(SurfaceSamples, TurnWithTheMeshAboutUp) {
  const Mesh mesh = RealCharacter();
  const Vertices a = SurfaceSamples(mesh.V, mesh.F, 1024);
  for (const float degrees : {90.0f, 33.0f}) {
    const Eigen::Matrix3f R =
        Eigen::AngleAxisf(degrees * static_cast<float>(M_PI) / 180, Eigen::Vector3f::UnitY())
            .toRotationMatrix();
    const Vertices turned = mesh.V * R.transpose();
    const Vertices b = SurfaceSamples(turned, mesh.F, 1024);
    const Eigen::ArrayXf moved = (a * R.transpose() - b).rowwise().norm().array();
    const float diagonal = (mesh.V.colwise().maxCoeff() - mesh.V.colwise().minCoeff()).norm();
    EXPECT_GE((moved < 1e-5f * diagonal).count(), 1000) << degrees << " degrees";
  }
}

}  // namespace
}  // namespace posetransfer::pipeline
