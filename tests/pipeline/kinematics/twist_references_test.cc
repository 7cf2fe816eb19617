#include "pipeline/kinematics/twist_references.h"

#include <cmath>
#include <string>
#include <utility>

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include "pipeline/kinematics/forward_kinematics.h"
#include "pipeline/kinematics/inverse_kinematics.h"
#include "pipeline/kinematics/rotation.h"
#include "pipeline/skeleton/standard_trees.h"
#include "tests/testing/random_poses.h"

namespace posetransfer::pipeline {
namespace {

using ::posetransfer::testing::MaxAbs;
using ::posetransfer::testing::MaxAngleBetween;
using ::posetransfer::testing::RandomRotations;
using ::posetransfer::testing::RandomSkeleton;

int Joint(const KinematicTree& tree, const std::string& name) { return *tree.JointIndex(name); }

// The reference row of `joint` as joint names ("" for none).
std::pair<std::string, std::string> ReferenceOf(const KinematicTree& tree,
                                                const at::Tensor& references,
                                                const std::string& joint) {
  const int64_t a = references[Joint(tree, joint)][0].item<int64_t>();
  const int64_t b = references[Joint(tree, joint)][1].item<int64_t>();
  if (a < 0) return {"", ""};
  return {tree.joint_names()[a], tree.joint_names()[b]};
}

TEST(TwistReferences, HipsAndShouldersTakeTheHingeBelowAndChestsTheirSides) {
  const KinematicTree& h = Humanoid24Tree();
  const at::Tensor r = TwistReferences(h);
  ASSERT_TRUE(r.defined());
  EXPECT_EQ(r.sizes(), (at::IntArrayRef{h.num_joints(), 2}));
  using Pair = std::pair<std::string, std::string>;
  EXPECT_EQ(ReferenceOf(h, r, "left_hip"), Pair("left_knee", "left_ankle"));
  EXPECT_EQ(ReferenceOf(h, r, "right_hip"), Pair("right_knee", "right_ankle"));
  EXPECT_EQ(ReferenceOf(h, r, "left_shoulder"), Pair("left_elbow", "left_wrist"));
  EXPECT_EQ(ReferenceOf(h, r, "right_shoulder"), Pair("right_elbow", "right_wrist"));
  EXPECT_EQ(ReferenceOf(h, r, "spine3"), Pair("right_collar", "left_collar"));
  int with_reference = 0;
  for (int j = 0; j < h.num_joints(); ++j) with_reference += r[j][0].item<int64_t>() >= 0;
  EXPECT_EQ(with_reference, 5);  // a knee's foot or a collar's arm is no hinge plane;
                                 // the pelvis is fitted to all its bones

  const KinematicTree& q = Quadruped26Tree();
  const at::Tensor rq = TwistReferences(q);
  ASSERT_TRUE(rq.defined());
  EXPECT_EQ(ReferenceOf(q, rq, "back_left_hip"), Pair("back_left_knee", "back_left_ankle"));
  EXPECT_EQ(ReferenceOf(q, rq, "front_right_shoulder"),
            Pair("front_right_elbow", "front_right_wrist"));
  EXPECT_EQ(ReferenceOf(q, rq, "chest"), Pair("front_right_shoulder", "front_left_shoulder"));
  EXPECT_EQ(ReferenceOf(q, rq, "pelvis"), Pair("", ""));  // the root's Kabsch fit decides
}

// Source skeletons whose `joint`'s reference stands at right angles to its bone.
at::Tensor WithSquareReference(const KinematicTree& tree, at::Tensor joints, int joint,
                               at::Generator& gen) {
  const at::Tensor references = TwistReferences(tree);
  const int64_t a = references[joint][0].item<int64_t>();
  const int64_t b = references[joint][1].item<int64_t>();
  const at::Tensor bone = joints.select(1, tree.primary_child()[joint]) - joints.select(1, joint);
  const at::Tensor axis = SafeNormalize(bone);
  at::Tensor side = at::randn(bone.sizes(), gen, bone.scalar_type());
  side = SafeNormalize(side - (side * axis).sum(-1, true) * axis);
  const at::Tensor old = joints.select(1, b) - joints.select(1, a);
  const at::Tensor moved = joints.select(1, a) + side * SafeNorm(old).unsqueeze(-1);
  // Move b's whole subtree with it, so that only the one angle changes.
  at::Tensor out = joints.clone();
  const at::Tensor shift = moved - joints.select(1, b);
  for (int j = 0; j < tree.num_joints(); ++j) {
    for (int up = j; up >= 0; up = tree.parents()[up]) {
      if (up == b) {
        out.select(1, j) += shift;
        break;
      }
    }
  }
  return out;
}

TEST(TwistReferences, IkRecoversATwistTheSkeletonShows) {
  at::Generator gen = at::detail::createCPUGenerator(7);
  const KinematicTree& tree = Humanoid24Tree();
  for (const char* name : {"left_hip", "right_shoulder", "spine3"}) {
    const int j = Joint(tree, name);
    const at::Tensor source =
        WithSquareReference(tree, RandomSkeleton(tree, 8, at::kDouble, gen), j, gen);
    // The target: the source with only joint j turned (its bone and its twist), every
    // other joint as in the source.
    at::Tensor local = at::eye(3, at::kDouble).expand({8, tree.num_joints(), 3, 3}).clone();
    const at::Tensor turn = RandomRotations({8}, at::kDouble, gen);
    local.select(1, j).copy_(turn);
    const at::Tensor global = GlobalRotations(tree, local);
    const at::Tensor target = ForwardKinematics(tree, source, global);

    const JointRotations plain = InverseKinematics(tree, source, target, at::Tensor());
    const JointRotations referenced =
        InverseKinematics(tree, source, target, at::Tensor(), {false, TwistReferences(tree)});
    EXPECT_LT(MaxAngleBetween(referenced.global.select(1, j), turn), 1e-6) << name;
    EXPECT_LT(MaxAbs(ForwardKinematics(tree, source, referenced.global) - target), 1e-9) << name;
    // Without the reference the twist is lost: its bone points right, the turn is wrong.
    EXPECT_GT(MaxAngleBetween(plain.global.select(1, j), turn), 0.3) << name;
  }
}

TEST(TwistReferences, StraightLimbsKeepTheGivenTwist) {
  at::Generator gen = at::detail::createCPUGenerator(8);
  const KinematicTree& tree = Humanoid24Tree();
  // Every reference along its joint's bone (the limbs straight, the collars on the spine's
  // line): the references say nothing, and the IK is the one with the given twist.
  at::Tensor source = RandomSkeleton(tree, 4, at::kDouble, gen);
  const at::Tensor references = TwistReferences(tree);
  for (int j = 0; j < tree.num_joints(); ++j) {
    const int64_t a = references[j][0].item<int64_t>();
    if (a < 0) continue;
    const int64_t b = references[j][1].item<int64_t>();
    const at::Tensor bone = source.select(1, tree.primary_child()[j]) - source.select(1, j);
    source.select(1, b).copy_(source.select(1, a) + 0.5 * bone);
  }
  const at::Tensor target =
      ForwardKinematics(tree, source, RandomRotations({4, tree.num_joints()}, at::kDouble, gen));
  const at::Tensor angle = at::rand({4, tree.num_joints()}, gen, at::kDouble) * 2.0 - 1.0;
  const at::Tensor twist = at::stack({angle.cos(), angle.sin()}, -1);
  const JointRotations given = InverseKinematics(tree, source, target, twist);
  const JointRotations referenced =
      InverseKinematics(tree, source, target, twist, {false, references});
  EXPECT_LT(MaxAbs(referenced.local - given.local), 1e-12);
}

TEST(TwistReferences, BlendsTowardsTheGivenTwistAsTheBendVanishes) {
  const at::Tensor bone = at::tensor({0.0, 1.0, 0.0}, at::kDouble).view({1, 1, 3});
  const at::Tensor given = at::tensor({1.0, 0.0}, at::kDouble).view({1, 1, 2});
  const at::Tensor has = at::ones({1}, at::kBool);
  // The target's reference a quarter turn about the bone from the source's, each at an
  // angle whose sine is `sine` to the bone.
  const auto twist_at = [&](double sine) {
    const double c = std::sqrt(1.0 - sine * sine);
    const at::Tensor s = at::tensor({sine, c, 0.0}, at::kDouble).view({1, 1, 3});
    const at::Tensor t = at::tensor({0.0, c, -sine}, at::kDouble).view({1, 1, 3});
    const at::Tensor cs = ReferenceTwist(bone, s, t, has, given)[0][0];
    return std::atan2(cs[1].item<double>(), cs[0].item<double>());
  };
  // x turned a quarter about +y lands on -z.
  EXPECT_NEAR(twist_at(0.95), M_PI / 2, 1e-9);
  EXPECT_NEAR(twist_at(kTwistReferenceFullSine + 1e-9), M_PI / 2, 1e-6);
  EXPECT_NEAR(twist_at(kTwistReferenceMinSine - 1e-3), 0.0, 1e-12);
  const double half = twist_at(0.5 * (kTwistReferenceMinSine + kTwistReferenceFullSine));
  EXPECT_NEAR(half, M_PI / 4, 1e-9);  // equal weights of 0 and a quarter turn
  // No reference: the given twist, whatever the vectors say.
  const at::Tensor x = at::tensor({1.0, 0.0, 0.0}, at::kDouble).view({1, 1, 3});
  const at::Tensor minus_z = at::tensor({0.0, 0.0, -1.0}, at::kDouble).view({1, 1, 3});
  const at::Tensor none = ReferenceTwist(bone, x, minus_z, at::zeros({1}, at::kBool), given);
  EXPECT_LT(MaxAbs(none - given), 1e-12);
}

}  // namespace
}  // namespace posetransfer::pipeline
