#include "pipeline/geometry/mesh.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "tests/testing/status_matchers.h"
#include "tests/testing/test_meshes.h"

namespace posetransfer::pipeline {
namespace {

using ::posetransfer::testing::IsOk;
using ::posetransfer::testing::StatusIs;
using ::testing::HasSubstr;

TEST(Mesh, ValidateAcceptsClosedMeshes) {
  for (int s = 0; s < 4; ++s) EXPECT_THAT(testing::Icosphere(s).Validate(), IsOk());
}

TEST(Mesh, ValidateRefusesNonFiniteCoordinates) {
  for (float bad : {std::numeric_limits<float>::quiet_NaN(),
                    std::numeric_limits<float>::infinity(),
                    -std::numeric_limits<float>::infinity()}) {
    Mesh mesh = testing::Icosphere(1);
    mesh.V(17, 2) = bad;
    EXPECT_THAT(mesh.Validate(),
                StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("vertex 17")));
  }
}

TEST(Mesh, ValidateRefusesOutOfRangeIndices) {
  for (int32_t bad : {-1, 42, 1 << 30}) {
    Mesh mesh = testing::Icosphere(1);  // 42 vertices
    mesh.F(5, 1) = bad;
    EXPECT_THAT(mesh.Validate(),
                StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("face 5")));
  }
}

TEST(Mesh, ValidateRefusesEmptyAndDegenerateMeshes) {
  EXPECT_THAT(Mesh{}.Validate(), StatusIs(absl::StatusCode::kInvalidArgument));
  Mesh no_faces = testing::Icosphere(0);
  no_faces.F.resize(0, 3);
  EXPECT_THAT(no_faces.Validate(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("no faces")));
  EXPECT_THAT(no_faces.Validate({.require_faces = false}), IsOk());
  Mesh collapsed = testing::Icosphere(0);
  collapsed.V.setConstant(0.25f);
  EXPECT_THAT(collapsed.Validate(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("same position")));
}

TEST(Mesh, ValidateAppliesLimits) {
  const Mesh mesh = testing::Icosphere(2);  // 162 vertices, 320 faces
  EXPECT_THAT(mesh.Validate({.max_vertices = 161}),
              StatusIs(absl::StatusCode::kResourceExhausted, HasSubstr("162 vertices")));
  EXPECT_THAT(mesh.Validate({.max_vertices = 162, .max_faces = 319}),
              StatusIs(absl::StatusCode::kResourceExhausted, HasSubstr("320 faces")));
  EXPECT_THAT(mesh.Validate({.max_vertices = 162, .max_faces = 320}), IsOk());
}

}  // namespace
}  // namespace posetransfer::pipeline
