#include "pipeline/geometry/unique_edges.h"

#include <gtest/gtest.h>

#include "tests/testing/test_meshes.h"

namespace posetransfer::pipeline {
namespace {

TEST(UniqueEdges, ClosedMeshesSatisfyEuler) {
  // A closed genus-0 triangle mesh has E = 3F / 2 and V - E + F = 2.
  for (int s = 0; s < 4; ++s) {
    const Mesh mesh = testing::Icosphere(s);
    const Edges E = UniqueEdges(mesh.F);
    EXPECT_EQ(E.rows() * 2, mesh.num_faces() * 3);
    EXPECT_EQ(mesh.num_vertices() - E.rows() + mesh.num_faces(), 2);
    for (Eigen::Index e = 0; e < E.rows(); ++e) {
      EXPECT_LT(E(e, 0), E(e, 1));
      if (e > 0) {
        EXPECT_TRUE(E(e - 1, 0) < E(e, 0) || (E(e - 1, 0) == E(e, 0) && E(e - 1, 1) < E(e, 1)));
      }
    }
  }
}

TEST(UniqueEdges, DropsDegenerateEdges) {
  Faces F(2, 3);
  F << 0, 1, 1, 0, 1, 2;
  const Edges E = UniqueEdges(F);
  ASSERT_EQ(E.rows(), 3);
  EXPECT_EQ(E(0, 0), 0);
  EXPECT_EQ(E(0, 1), 1);
  EXPECT_EQ(E(2, 0), 1);
  EXPECT_EQ(E(2, 1), 2);
}

}  // namespace
}  // namespace posetransfer::pipeline
