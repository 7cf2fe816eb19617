#include "pipeline/geometry/vertex_normals.h"

#include <gtest/gtest.h>

#include "tests/testing/test_meshes.h"

namespace posetransfer::pipeline {
namespace {

// A sphere about the origin: every normal is the direction of its vertex (Icosphere's
// triangles wind counter-clockwise seen from outside).
void ExpectRadial(const Mesh& sphere, const Vertices& normals) {
  ASSERT_EQ(normals.rows(), sphere.num_vertices());
  for (Eigen::Index v = 0; v < normals.rows(); ++v) {
    EXPECT_NEAR(normals.row(v).norm(), 1.0, 1e-5);
    EXPECT_GT(normals.row(v).dot(sphere.V.row(v).normalized()), 0.99) << "vertex " << v;
  }
}

TEST(VertexNormals, PointOutOfASphere) {
  const Mesh sphere = testing::Icosphere(2);
  ExpectRadial(sphere, VertexNormals(sphere.V, sphere.F));
}

TEST(OutwardVertexNormals, PointOutWhicheverWayTheTrianglesWind) {
  Mesh sphere = testing::Icosphere(2);
  ExpectRadial(sphere, OutwardVertexNormals(sphere.V, sphere.F));
  sphere.F.col(1).swap(sphere.F.col(2));
  ExpectRadial(sphere, OutwardVertexNormals(sphere.V, sphere.F));
  // Away from the origin too: the volume is taken about the vertices' centroid.
  sphere.V.rowwise() += Eigen::RowVector3f(5.0f, -3.0f, 2.0f);
  const Vertices normals = OutwardVertexNormals(sphere.V, sphere.F);
  sphere.V.rowwise() -= Eigen::RowVector3f(5.0f, -3.0f, 2.0f);
  ExpectRadial(sphere, normals);
}

TEST(VertexNormals, ZeroWhereNoTriangleHasArea) {
  Vertices V(5, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 2, 2, 2, 3, 3, 3;
  Faces F(2, 3);
  F << 0, 1, 2, 3, 3, 4;  // the second triangle has no area; vertex 4 is on no other
  const Vertices normals = VertexNormals(V, F);
  for (int v = 0; v < 3; ++v) EXPECT_NEAR(std::abs(normals(v, 2)), 1.0, 1e-6);
  EXPECT_EQ(normals.row(3).squaredNorm(), 0.0f);
  EXPECT_EQ(normals.row(4).squaredNorm(), 0.0f);
}

}  // namespace
}  // namespace posetransfer::pipeline
