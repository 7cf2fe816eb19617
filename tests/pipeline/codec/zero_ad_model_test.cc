#include "pipeline/codec/zero_ad_model.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "tests/testing/status_matchers.h"
#include "tests/testing/zero_ad_files.h"

namespace posetransfer::pipeline {
namespace {

using ::posetransfer::testing::StatusIs;
using ::testing::HasSubstr;

// Bone 1 of TwoBoneModel turned a quarter turn about +Z at its joint.
std::vector<BoneState> ElbowBent() {
  std::vector<BoneState> pose = testing::TwoBoneModel().bind_states;
  pose[1].rotation = Eigen::Quaternionf(Eigen::AngleAxisf(M_PI / 2, Eigen::Vector3f::UnitZ()));
  return pose;
}

TEST(ZeroAdModel, ParsesWhatWasWritten) {
  const ZeroAdModel written = testing::TwoBoneModel();
  PT_ASSERT_OK_AND_ASSIGN(const ZeroAdModel model, ParseZeroAdModel(testing::PmdBytes(written)));
  EXPECT_EQ(model.mesh.V, written.mesh.V);
  EXPECT_EQ(model.mesh.F, written.mesh.F);
  EXPECT_EQ(model.bones, written.bones);
  EXPECT_EQ(model.weights, written.weights);
  ASSERT_EQ(model.bind_states.size(), 2u);
  EXPECT_EQ(model.bind_states[1].translation, Eigen::Vector3f(0, 1, 0));
  ASSERT_EQ(model.prop_points.size(), 1u);
  EXPECT_EQ(model.prop_points[0].name, "head");
  EXPECT_EQ(model.prop_points[0].bone, 1);
}

TEST(ZeroAdModel, BindPoseLeavesTheMeshAndAPoseMovesItsBones) {
  const ZeroAdModel model = testing::TwoBoneModel();
  PT_ASSERT_OK_AND_ASSIGN(const Vertices rest, PoseZeroAdModel(model, model.bind_states));
  EXPECT_TRUE(rest.isApprox(model.mesh.V, 1e-6f));
  PT_ASSERT_OK_AND_ASSIGN(const Vertices bent, PoseZeroAdModel(model, ElbowBent()));
  // Bone 0's vertices stay; (0,2,0) turns about (0,1,0) to (-1,1,0); (1,1,0), half on each
  // bone, goes halfway between staying and turning to (0,2,0).
  EXPECT_TRUE(bent.row(1).isApprox(Eigen::RowVector3f(1, 0, 0), 1e-6f));
  EXPECT_TRUE(bent.row(2).isApprox(Eigen::RowVector3f(-1, 1, 0), 1e-6f));
  EXPECT_TRUE(bent.row(3).isApprox(Eigen::RowVector3f(0.5f, 1.5f, 0), 1e-6f));
  EXPECT_THAT(PoseZeroAdModel(model, {BoneState{}}).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("1 bones")));
}

TEST(ZeroAdModel, PropPointsFollowTheirBone) {
  const ZeroAdModel model = testing::TwoBoneModel();
  PT_ASSERT_OK_AND_ASSIGN(const BoneState rest, PropPointState(model, "head", {}));
  EXPECT_TRUE(rest.translation.isApprox(Eigen::Vector3f(0, 1.5f, 0)));
  PT_ASSERT_OK_AND_ASSIGN(const BoneState bent, PropPointState(model, "head", ElbowBent()));
  EXPECT_TRUE(bent.translation.isApprox(Eigen::Vector3f(-0.5f, 1, 0), 1e-6f));
  EXPECT_TRUE(bent.Apply(Eigen::Vector3f(0, 1, 0)).isApprox(Eigen::Vector3f(-1.5f, 1, 0), 1e-6f));
  EXPECT_THAT(PropPointState(model, "tail", {}).status(), StatusIs(absl::StatusCode::kNotFound));
}

TEST(ZeroAdModel, RefusesBrokenFiles) {
  const std::string good = testing::PmdBytes(testing::TwoBoneModel());
  for (size_t n = 0; n < good.size(); n += 7) {
    EXPECT_THAT(ParseZeroAdModel(good.substr(0, n)).status(),
                StatusIs(absl::StatusCode::kInvalidArgument))
        << n << " bytes";
  }
  std::string magic = good;
  magic[1] = 'X';
  EXPECT_THAT(ParseZeroAdModel(magic).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("PSMD")));
  std::string version = good;
  version[4] = 9;
  EXPECT_THAT(ParseZeroAdModel(version).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("version 9")));

  ZeroAdModel model = testing::TwoBoneModel();
  model.mesh.F(1, 2) = 40;
  EXPECT_THAT(ParseZeroAdModel(testing::PmdBytes(model)).status(),
              StatusIs(absl::StatusCode::kInvalidArgument));
  model = testing::TwoBoneModel();
  model.mesh.V(2, 1) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THAT(ParseZeroAdModel(testing::PmdBytes(model)).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("non-finite")));
  model = testing::TwoBoneModel();
  model.bones[2][0] = 7;
  EXPECT_THAT(ParseZeroAdModel(testing::PmdBytes(model)).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("vertex 2 has bone 7")));
  model = testing::TwoBoneModel();
  model.weights[4] = {0, 0, 0, 0};
  EXPECT_THAT(ParseZeroAdModel(testing::PmdBytes(model)).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("vertex 4 has no bone weight")));
  model = testing::TwoBoneModel();
  model.prop_points[0].bone = 5;
  EXPECT_THAT(ParseZeroAdModel(testing::PmdBytes(model)).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("names bone 5")));

  MeshLimits small;
  small.max_vertices = 4;
  EXPECT_THAT(ParseZeroAdModel(good, small).status(),
              StatusIs(absl::StatusCode::kResourceExhausted));
}

TEST(ZeroAdAnimation, ParsesFramesAndRefusesBrokenFiles) {
  ZeroAdAnimation written;
  written.num_bones = 2;
  written.frames = {testing::TwoBoneModel().bind_states, ElbowBent()};
  const std::string good = testing::PsaBytes(written);
  PT_ASSERT_OK_AND_ASSIGN(const ZeroAdAnimation animation, ParseZeroAdAnimation(good));
  ASSERT_EQ(animation.frames.size(), 2u);
  EXPECT_EQ(animation.num_bones, 2);
  EXPECT_TRUE(animation.frames[1][1].rotation.isApprox(ElbowBent()[1].rotation));

  for (size_t n = 0; n < good.size(); n += 5) {
    EXPECT_THAT(ParseZeroAdAnimation(good.substr(0, n)).status(),
                StatusIs(absl::StatusCode::kInvalidArgument))
        << n << " bytes";
  }
  written.frames.clear();
  EXPECT_THAT(ParseZeroAdAnimation(testing::PsaBytes(written)).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("no frames")));
  written.frames = {ElbowBent()};
  written.frames[0][0].rotation = Eigen::Quaternionf(0, 0, 0, 0);
  EXPECT_THAT(ParseZeroAdAnimation(testing::PsaBytes(written)).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("zero rotation")));
}

}  // namespace
}  // namespace posetransfer::pipeline
