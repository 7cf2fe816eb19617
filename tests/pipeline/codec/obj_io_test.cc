#include "pipeline/codec/obj_io.h"

#include <gtest/gtest.h>

#include "tests/testing/status_matchers.h"
#include "tests/testing/test_meshes.h"

namespace posetransfer::pipeline {
namespace {

using ::posetransfer::testing::StatusIs;
using ::testing::HasSubstr;

TEST(ObjIo, RoundTripKeepsOrderAndFloatsExactly) {
  Mesh mesh = testing::Shuffled(testing::Icosphere(3), 9);
  mesh.V *= 0.123456789f;
  PT_ASSERT_OK_AND_ASSIGN(const Mesh parsed, ParseObj(FormatObj(mesh)));
  EXPECT_EQ(parsed.V, mesh.V);
  EXPECT_EQ(parsed.F, mesh.F);
}

TEST(ObjIo, ParsesPolygonsSlashesAndRelativeIndices) {
  const std::string text =
      "# quad and triangle\nmtllib x.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0 0.5 0.5 0.5\nv 0 1 0\n"
      "vt 0 0\nvn 0 0 1\ng part\nf 1/1/1 2/1/1 3//1 4\r\nf -4 -3 -1\n";
  PT_ASSERT_OK_AND_ASSIGN(const Mesh mesh, ParseObj(text));
  ASSERT_EQ(mesh.num_vertices(), 4);
  ASSERT_EQ(mesh.num_faces(), 3);
  EXPECT_EQ(mesh.F.row(0), Eigen::RowVector3i(0, 1, 2));
  EXPECT_EQ(mesh.F.row(1), Eigen::RowVector3i(0, 2, 3));
  EXPECT_EQ(mesh.F.row(2), Eigen::RowVector3i(0, 1, 3));
  EXPECT_EQ(mesh.V(2, 1), 1.0f);
}

TEST(ObjIo, RefusesMalformedLines) {
  EXPECT_THAT(ParseObj("v 0 0\n"), StatusIs(absl::StatusCode::kInvalidArgument,
                                            HasSubstr("line 1")));
  EXPECT_THAT(ParseObj("v 0 0 zero\n"), StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(ParseObj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n"),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("line 4")));
  EXPECT_THAT(ParseObj("v 0 0 0\nf 0 1 1\n"), StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(ParseObj("v 0 0 0\nf 1 1\n"), StatusIs(absl::StatusCode::kInvalidArgument));
}

}  // namespace
}  // namespace posetransfer::pipeline
