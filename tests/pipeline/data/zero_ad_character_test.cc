#include "pipeline/data/zero_ad_character.h"

#include <gtest/gtest.h>

#include "tests/testing/status_matchers.h"
#include "tests/testing/zero_ad_files.h"

namespace posetransfer::pipeline {
namespace {

using ::posetransfer::testing::IsOk;
using ::posetransfer::testing::StatusIs;

// A rigid one-triangle prop.
ZeroAdModel Hat() {
  ZeroAdModel hat;
  hat.mesh.V.resize(3, 3);
  hat.mesh.V << 0, 0, 0, 0.1f, 0, 0, 0, 0.1f, 0.1f;
  hat.mesh.F.resize(1, 3);
  hat.mesh.F << 0, 1, 2;
  return hat;
}

TEST(ZeroAdCharacter, MergesCopiesAttachesPropsAndScales) {
  std::vector<std::pair<std::string, ZeroAdModel>> props;
  props.emplace_back("head", Hat());
  PT_ASSERT_OK_AND_ASSIGN(const ZeroAdCharacter character,
                          ZeroAdCharacter::Make(testing::TwoBoneModel(), std::move(props)));
  // The body's copy of vertex 0 is merged: 4 body vertices, then the hat's 3.
  EXPECT_EQ(character.num_vertices(), 7);
  EXPECT_EQ(character.num_bones(), 2);

  std::vector<BoneState> pose = testing::TwoBoneModel().bind_states;
  pose[1].rotation = Eigen::Quaternionf(Eigen::AngleAxisf(M_PI / 2, Eigen::Vector3f::UnitZ()));
  PT_ASSERT_OK_AND_ASSIGN(const Mesh mesh, character.Posed(pose, 2.0f));
  ASSERT_EQ(mesh.num_vertices(), 7);
  EXPECT_THAT(mesh.Validate(), IsOk());
  // The face that used the copy now uses vertex 0.
  EXPECT_EQ(mesh.F.row(1), Eigen::RowVector3i(0, 3, 2));
  EXPECT_EQ(mesh.F.row(3), Eigen::RowVector3i(4, 5, 6));
  EXPECT_TRUE(mesh.V.row(2).isApprox(Eigen::RowVector3f(-2, 2, 0), 1e-6f));
  // The hat sits on the head prop point, (-0.5, 1, 0) in this pose, and turns with bone 1.
  EXPECT_TRUE(mesh.V.row(4).isApprox(Eigen::RowVector3f(-1, 2, 0), 1e-6f));
  EXPECT_TRUE(mesh.V.row(5).isApprox(Eigen::RowVector3f(-1, 2.2f, 0), 1e-6f));
  // The file's left-handed frame is mirrored into the pipeline's: z -> -z.
  EXPECT_TRUE(mesh.V.row(6).isApprox(Eigen::RowVector3f(-1.2f, 2, -0.2f), 1e-6f));
}

TEST(ZeroAdCharacter, RefusesUnknownPropPointsAndSkinnedProps) {
  std::vector<std::pair<std::string, ZeroAdModel>> props;
  props.emplace_back("tail", Hat());
  EXPECT_THAT(ZeroAdCharacter::Make(testing::TwoBoneModel(), std::move(props)).status(),
              StatusIs(absl::StatusCode::kNotFound));
  props.clear();
  props.emplace_back("head", testing::TwoBoneModel());
  EXPECT_THAT(ZeroAdCharacter::Make(testing::TwoBoneModel(), std::move(props)).status(),
              StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(ZeroAdCharacter::Make(Hat(), {}).status(),
              StatusIs(absl::StatusCode::kInvalidArgument));
}

}  // namespace
}  // namespace posetransfer::pipeline
