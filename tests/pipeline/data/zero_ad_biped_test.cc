#include "pipeline/data/zero_ad_biped.h"

#include <gtest/gtest.h>

#include "tests/testing/status_matchers.h"
#include "tests/testing/zero_ad_files.h"

namespace posetransfer::pipeline {
namespace {

using ::posetransfer::testing::StatusIs;

// `x` (file frame) scaled and mirrored into the pipeline's frame.
Eigen::RowVector3d Ours(double x, double y, double z, double scale) {
  return Eigen::RowVector3d(x, y, -z) * scale;
}

TEST(ZeroAdBipedKeypoints, PlacesJointsAsTheGeneratorDoes) {
  const ZeroAdModel body = testing::BipedModel();
  PT_ASSERT_OK_AND_ASSIGN(const ZeroAdBipedKeypoints rig, ZeroAdBipedKeypoints::Make(body));
  PT_ASSERT_OK_AND_ASSIGN(const Keypoints K, rig.Posed(body.bind_states, 0.5));
  ASSERT_EQ(K.rows(), 24);
  // The pelvis 0.88 x 0.2 above the thighs' middle; the hips at the thighs' origins.
  const double pelvis = 2.3 + 0.88 * 0.2;
  EXPECT_TRUE(K.row(0).isApprox(Ours(0, pelvis, 0, 0.5), 1e-6));
  EXPECT_TRUE(K.row(1).isApprox(Ours(0.2, 2.3, 0, 0.5), 1e-6));
  // spine1/2/3 at 0.30, 0.63, 0.75 of the way to the neck.
  for (const auto& [joint, share] : {std::pair{3, 0.30}, std::pair{6, 0.63}, std::pair{9, 0.75}}) {
    EXPECT_TRUE(K.row(joint).isApprox(Ours(0, pelvis + share * (3.6 - pelvis), 0, 0.5), 1e-6))
        << joint;
  }
  EXPECT_TRUE(K.row(12).isApprox(Ours(0, 3.6, 0, 0.5), 1e-6));
  // Toes 0.6 of the way from the ankle to the foremost (-Z) vertex on the foot: ahead in
  // +Z once mirrored.
  EXPECT_TRUE(K.row(10).isApprox(Ours(0.4, 0.04, -0.3, 0.5), 1e-6));
  EXPECT_TRUE(K.row(11).isApprox(Ours(-0.4, 0.04, -0.24, 0.5), 1e-6));
  EXPECT_GT(K(10, 2), K(7, 2));
}

TEST(ZeroAdBipedKeypoints, FollowTheirBones) {
  const ZeroAdModel body = testing::BipedModel();
  PT_ASSERT_OK_AND_ASSIGN(const ZeroAdBipedKeypoints rig, ZeroAdBipedKeypoints::Make(body));
  // The chest turned a quarter turn about +X at its origin: spine3, fixed in the chest,
  // swings from above it to in front of it; the hips stay.
  std::vector<BoneState> pose = body.bind_states;
  pose[3].rotation = Eigen::Quaternionf(Eigen::AngleAxisf(M_PI / 2, Eigen::Vector3f::UnitX()));
  PT_ASSERT_OK_AND_ASSIGN(const Keypoints K, rig.Posed(pose, 1.0));
  const double pelvis = 2.3 + 0.88 * 0.2;
  const double above = pelvis + 0.75 * (3.6 - pelvis) - 2.8;
  EXPECT_TRUE(K.row(9).isApprox(Ours(0, 2.8, above, 1.0), 1e-5));
  EXPECT_TRUE(K.row(1).isApprox(Ours(0.2, 2.3, 0, 1.0), 1e-6));
  EXPECT_THAT(rig.Posed({}, 1.0).status(), StatusIs(absl::StatusCode::kInvalidArgument));
}

TEST(ZeroAdBipedKeypoints, RefusesOtherSkeletons) {
  ZeroAdModel body = testing::BipedModel();
  body.bind_states.pop_back();
  EXPECT_THAT(ZeroAdBipedKeypoints::Make(body).status(),
              StatusIs(absl::StatusCode::kInvalidArgument));
  body = testing::BipedModel();
  body.bones[2] = {0, -1, -1, -1};
  body.bones[3] = {0, -1, -1, -1};
  EXPECT_THAT(ZeroAdBipedKeypoints::Make(body).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::HasSubstr("foot bone 35")));
}

}  // namespace
}  // namespace posetransfer::pipeline
