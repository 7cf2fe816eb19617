#include "pipeline/kinematics/inverse_kinematics.h"

#include <functional>
#include <vector>

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include "pipeline/kinematics/forward_kinematics.h"
#include "pipeline/kinematics/linear_blend_skinning.h"
#include "pipeline/kinematics/rotation.h"
#include "pipeline/skeleton/standard_trees.h"
#include "tests/testing/random_poses.h"

namespace posetransfer::pipeline {
namespace {

using ::posetransfer::testing::MakeRandomPose;
using ::posetransfer::testing::MaxAngleBetween;
using ::posetransfer::testing::MaxAbs;
using ::posetransfer::testing::RandomRotations;
using ::posetransfer::testing::RandomSkeleton;
using ::posetransfer::testing::TwistAxes;

const KinematicTree* const kTrees[] = {&Humanoid24Tree(), &Quadruped26Tree()};

TEST(InverseKinematics, RecoversRandomRotationsGivenTrueTwist) {
  at::Generator gen = at::detail::createCPUGenerator(1);
  for (const KinematicTree* tree : kTrees) {
    const at::Tensor source = RandomSkeleton(*tree, 16, at::kFloat, gen);
    const auto pose = MakeRandomPose(*tree, source, gen);
    const JointRotations ik = InverseKinematics(*tree, source, pose.target, pose.twist);
    EXPECT_LT(MaxAngleBetween(ik.local, pose.local), 1e-4) << tree->name();
    EXPECT_LT(MaxAngleBetween(ik.global, GlobalRotations(*tree, pose.local)), 1e-4);
    EXPECT_LT(MaxAbs(ForwardKinematics(*tree, source, ik.global) - pose.target), 1e-5);
  }
}

TEST(InverseKinematics, ScalingOrTranslatingTheTargetChangesNothing) {
  at::Generator gen = at::detail::createCPUGenerator(2);
  for (const KinematicTree* tree : kTrees) {
    const at::Tensor source = RandomSkeleton(*tree, 4, at::kDouble, gen);
    const auto pose = MakeRandomPose(*tree, source, gen);
    for (double scale : {1e-3, 0.37, 2.0, 55.0, 1e4}) {
      const at::Tensor moved =
          pose.target * scale + at::randn({4, 1, 3}, gen, at::kDouble) * 100.0;
      for (bool keep : {false, true}) {
        const JointRotations a =
            InverseKinematics(*tree, source, pose.target, pose.twist, {keep});
        const JointRotations b = InverseKinematics(*tree, source, moved, pose.twist, {keep});
        // Only rounding differs: bones of 1e-4 on an offset of 1e2 keep ~1e-10 precision.
        EXPECT_LT(MaxAbs(a.global - b.global), 1e-7) << tree->name() << " " << scale;
        EXPECT_LT(MaxAbs(ForwardKinematics(*tree, source, a.global) -
                         ForwardKinematics(*tree, source, b.global)),
                  1e-7);
      }
    }
  }
}

TEST(InverseKinematics, TargetEqualToSourceGivesIdentityTransforms) {
  at::Generator gen = at::detail::createCPUGenerator(3);
  for (const KinematicTree* tree : kTrees) {
    const at::Tensor source = RandomSkeleton(*tree, 3, at::kFloat, gen);
    const JointRotations ik = InverseKinematics(*tree, source, source, at::Tensor());
    const at::Tensor eye = at::eye(3, source.options());
    EXPECT_LT(MaxAbs(ik.local - eye), 1e-5);
    EXPECT_LT(MaxAbs(ik.global - eye), 1e-5);
    const at::Tensor A =
        BoneTransforms(source, ik.global, ForwardKinematics(*tree, source, ik.global));
    EXPECT_LT(MaxAbs(A.narrow(-1, 0, 3) - eye), 1e-5);
    EXPECT_LT(MaxAbs(A.select(-1, 3)), 1e-5);
  }
}

TEST(InverseKinematics, KeepSourceOrientationRemovesTheRootRotation) {
  at::Generator gen = at::detail::createCPUGenerator(4);
  for (const KinematicTree* tree : kTrees) {
    const at::Tensor source = RandomSkeleton(*tree, 5, at::kDouble, gen);
    const at::Tensor R = RandomRotations({5}, at::kDouble, gen);
    // The target is the source turned rigidly: the same pose in another orientation.
    const at::Tensor turned = at::matmul(source, R.transpose(-1, -2));
    const JointRotations moved = InverseKinematics(*tree, source, turned, at::Tensor());
    EXPECT_LT(MaxAngleBetween(moved.global.select(1, 0), R), 1e-9);
    const JointRotations kept =
        InverseKinematics(*tree, source, turned, at::Tensor(), {.keep_source_orientation = true});
    EXPECT_LT(MaxAbs(kept.global - at::eye(3, source.options())), 1e-9) << tree->name();
  }
}

TEST(InverseKinematics, BatchOfEightEqualsEightSingleCalls) {
  at::Generator gen = at::detail::createCPUGenerator(5);
  for (const KinematicTree* tree : kTrees) {
    const at::Tensor source = RandomSkeleton(*tree, 8, at::kFloat, gen);
    const auto pose = MakeRandomPose(*tree, source, gen);
    const JointRotations batch = InverseKinematics(*tree, source, pose.target, pose.twist);
    for (int64_t i = 0; i < 8; ++i) {
      const JointRotations one =
          InverseKinematics(*tree, source.narrow(0, i, 1), pose.target.narrow(0, i, 1),
                            pose.twist.narrow(0, i, 1));
      EXPECT_LT(MaxAbs(one.global - batch.global.narrow(0, i, 1)), 1e-6);
      EXPECT_LT(MaxAbs(one.local - batch.local.narrow(0, i, 1)), 1e-6);
    }
  }
}

TEST(InverseKinematics, LeafJointsGetTheirParentsRotationTimesTheirTwist) {
  at::Generator gen = at::detail::createCPUGenerator(6);
  for (const KinematicTree* tree : kTrees) {
    const at::Tensor source = RandomSkeleton(*tree, 2, at::kDouble, gen);
    const auto pose = MakeRandomPose(*tree, source, gen);
    const at::Tensor twist = at::randn({2, tree->num_joints(), 2}, gen, at::kDouble);
    const JointRotations ik = InverseKinematics(*tree, source, pose.target, twist);
    const at::Tensor axes = TwistAxes(*tree, source);
    for (int j = 0; j < tree->num_joints(); ++j) {
      if (!tree->is_leaf(j)) continue;
      const at::Tensor expected =
          at::matmul(ik.global.select(1, tree->parents()[j]),
                     TwistRotation(axes.select(1, j), twist.select(1, j)));
      EXPECT_LT(MaxAbs(ik.global.select(1, j) - expected), 1e-12) << tree->joint_names()[j];
    }
  }
}

TEST(InverseKinematics, ParallelAndAntiParallelBonesAreFiniteAndExact) {
  // A straight chain root -> a -> b -> c, folded back on itself and kept straight.
  const auto tree = KinematicTree::Create(
      "chain", {"root", "side", "a", "b", "c"}, {-1, 0, 0, 2, 3}, {2, -1, 3, 4, -1});
  ASSERT_TRUE(tree.ok()) << tree.status();
  const at::Tensor source = at::tensor({0.0, 0.0, 0.0, 0.3, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 2.0,
                                        0.0, 0.0, 3.0, 0.0},
                                       at::kDouble)
                                .view({1, 5, 3});
  const at::Tensor folded = source.clone();
  folded.select(1, 4).copy_(at::tensor({0.0, 1.0, 0.0}, at::kDouble));  // c back onto a
  const at::Tensor nearly = folded.clone();
  nearly.select(1, 4).add_(at::tensor({1e-9, 0.0, 0.0}, at::kDouble));
  for (const at::Tensor& target : {source, folded, nearly}) {
    const at::Tensor t = target.clone().requires_grad_(true);
    const JointRotations ik = InverseKinematics(*tree, source, t, at::Tensor());
    const at::Tensor posed = ForwardKinematics(*tree, source, ik.global);
    EXPECT_TRUE(at::isfinite(ik.global).all().item<bool>());
    EXPECT_LT(MaxAbs(posed - target), 1e-7);
    const at::Tensor eye = at::eye(3, source.options());
    EXPECT_LT(MaxAbs(at::matmul(ik.global, ik.global.transpose(-1, -2)) - eye), 1e-12);
    EXPECT_NEAR(at::linalg_det(ik.global).min().item<double>(), 1.0, 1e-12);
    posed.sum().backward();
    EXPECT_TRUE(at::isfinite(t.grad()).all().item<bool>());
  }
}

// Central differences of a scalar function of a double tensor, element by element.
at::Tensor NumericalGradient(const std::function<at::Tensor(const at::Tensor&)>& f,
                             const at::Tensor& x, double h = 1e-6) {
  at::Tensor grad = at::zeros_like(x);
  at::Tensor flat = x.clone().contiguous().view(-1);
  for (int64_t i = 0; i < flat.numel(); ++i) {
    const double saved = flat[i].item<double>();
    flat[i] = saved + h;
    const double up = f(flat.view(x.sizes())).item<double>();
    flat[i] = saved - h;
    const double down = f(flat.view(x.sizes())).item<double>();
    flat[i] = saved;
    grad.view(-1)[i] = (up - down) / (2 * h);
  }
  return grad;
}

TEST(Kinematics, GradientsOfIkFkLbsMatchFiniteDifferences) {
  at::Generator gen = at::detail::createCPUGenerator(7);
  const KinematicTree& tree = Humanoid24Tree();
  const int64_t b = 2, k = tree.num_joints(), n = 6;
  const at::Tensor source = RandomSkeleton(tree, b, at::kDouble, gen);
  const at::Tensor target = MakeRandomPose(tree, source, gen).target;
  const at::Tensor twist = at::randn({b, k, 2}, gen, at::kDouble);
  const at::Tensor V = at::randn({b, n, 3}, gen, at::kDouble);
  const at::Tensor W = at::softmax(at::randn({b, n, k}, gen, at::kDouble), -1);
  // Fixed random read-outs so every output entry contributes.
  const at::Tensor r_local = at::randn({b, k, 3, 3}, gen, at::kDouble);
  const at::Tensor r_joints = at::randn({b, k, 3}, gen, at::kDouble);
  const at::Tensor r_vertices = at::randn({b, n, 3}, gen, at::kDouble);
  for (bool keep : {false, true}) {
    auto loss = [&](const at::Tensor& ks, const at::Tensor& kt, const at::Tensor& tw,
                    const at::Tensor& v, const at::Tensor& w) {
      const JointRotations ik = InverseKinematics(tree, ks, kt, tw, {keep});
      const at::Tensor posed = ForwardKinematics(tree, ks, ik.global);
      const at::Tensor skinned = LinearBlendSkinning(v, w, BoneTransforms(ks, ik.global, posed));
      return (ik.local * r_local).sum() + (posed * r_joints).sum() +
             (skinned * r_vertices).sum();
    };
    std::vector<at::Tensor> inputs = {source.clone(), target.clone(), twist.clone(), V.clone(),
                                      W.clone()};
    for (at::Tensor& x : inputs) x.requires_grad_(true);
    loss(inputs[0], inputs[1], inputs[2], inputs[3], inputs[4]).backward();
    for (size_t i = 0; i < inputs.size(); ++i) {
      const auto numeric = NumericalGradient(
          [&](const at::Tensor& x) {
            std::vector<at::Tensor> args = {source, target, twist, V, W};
            args[i] = x;
            return loss(args[0], args[1], args[2], args[3], args[4]);
          },
          inputs[i].detach());
      const double scale = 1.0 + MaxAbs(numeric);
      EXPECT_LT(MaxAbs(inputs[i].grad() - numeric) / scale, 1e-6)
          << "input " << i << " keep_source_orientation " << keep;
    }
  }
}

}  // namespace
}  // namespace posetransfer::pipeline
