// Joint placement from skinning weights: the band centroid, which joints it moves, and
// what it does for a shipped model's keypoints on characters it has not seen.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <ATen/ATen.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <torch/nn.h>

#include "pipeline/inference/pose_transfer_runner.h"
#include "pipeline/model/joint_placement.h"
#include "pipeline/model/pose_transfer_net.h"
#include "pipeline/kinematics/tensor_convert.h"
#include "pipeline/skeleton/standard_trees.h"
#include "pipeline/synth/character.h"
#include "tests/testing/status_matchers.h"
#include "tests/testing/unseen_characters.h"

namespace posetransfer::pipeline {
namespace {

using ::posetransfer::testing::StatusIs;

// A small untrained humanoid network (seeded), outside training.
PoseTransferNet UntrainedHumanoidNet(uint64_t seed) {
  at::manual_seed(seed);
  PoseTransferNet net(Humanoid24Tree(), PoseTransferNetOptions{16, 32, 32});
  net->eval();
  return net;
}

// A tube along +X (x in [0, 1], radius 0.05) whose weights pass from left_hip's bone to
// left_knee's around x = 0.6: the knee's band centroid is on the axis at x = 0.6. Joints
// with no band (and the root, without weight) get the tube's mean.
TEST(JointPlacement, BandCentroidIsWhereTheBonesMeet) {
  const KinematicTree& tree = Humanoid24Tree();
  const int64_t rings = 201, around = 16;
  const at::Tensor x = at::linspace(0, 1, rings).repeat_interleave(around);
  const at::Tensor angle = at::arange(around).repeat(rings) * (2 * M_PI / around);
  const at::Tensor points =
      at::stack({x, 0.05 * angle.cos(), 0.05 * angle.sin()}, -1).unsqueeze(0).to(at::kFloat);
  const at::Tensor thigh = at::sigmoid((0.6 - x) / 0.03).to(at::kFloat);
  at::Tensor weights = at::zeros({1, rings * around, tree.num_joints()});
  const int hip = tree.JointIndex("left_hip").value(), knee = tree.JointIndex("left_knee").value();
  weights.select(2, hip).copy_(thigh);
  weights.select(2, knee).copy_(1 - thigh);
  const at::Tensor c = WeightBoundaryCentroids(tree, points, weights);
  ASSERT_EQ(c.sizes().vec(), (std::vector<int64_t>{1, tree.num_joints(), 3}));
  EXPECT_NEAR(c[0][knee][0].item<double>(), 0.6, 1e-3);
  EXPECT_NEAR(c[0][knee][1].item<double>(), 0.0, 1e-4);
  EXPECT_NEAR(c[0][knee][2].item<double>(), 0.0, 1e-4);
  const int ankle = tree.JointIndex("left_ankle").value();
  EXPECT_NEAR(c[0][ankle][0].item<double>(), 0.5, 1e-4);
  EXPECT_NEAR(c[0][0][0].item<double>(), 0.5, 1e-4);
}

// The limbs' far joints, and nothing nearer the body, in both shipped trees.
TEST(JointPlacement, PlacesTheLimbsFarJoints) {
  auto names = [](const KinematicTree& tree) {
    std::vector<std::string> out;
    for (int64_t j : WeightPlacedJoints(tree)) out.push_back(tree.joint_names()[j]);
    return out;
  };
  EXPECT_THAT(names(Humanoid24Tree()),
              ::testing::UnorderedElementsAre("left_knee", "right_knee", "left_ankle",
                                              "right_ankle", "left_foot", "right_foot",
                                              "left_elbow", "right_elbow", "left_wrist",
                                              "right_wrist", "left_hand", "right_hand"));
  const std::vector<std::string> q = names(Quadruped26Tree());
  EXPECT_EQ(q.size(), 12u);
  EXPECT_THAT(q, ::testing::Contains("back_left_knee"));
  EXPECT_THAT(q, ::testing::Not(::testing::Contains("back_left_hip")));
  EXPECT_THAT(q, ::testing::Not(::testing::Contains("front_left_shoulder")));
}

// Rounds move exactly the placed joints, half the way to the band centroids of the
// pooled points' weights; without rounds nothing moves.
TEST(JointPlacement, MovesOnlyThePlacedJoints) {
  torch::NoGradGuard no_grad;
  PoseTransferNet net = UntrainedHumanoidNet(5);
  const synth::Character c = synth::BuildCharacter(Humanoid24Tree(), "p", 4);
  const MeshAnalysis detected = net->Analyze(JointsToTensor(c.train.mesh.V).to(at::kFloat));
  MeshAnalysis none = detected, placed = detected;
  PlaceJointsFromWeights(*net, none, 0);
  EXPECT_TRUE(none.keypoints.equal(detected.keypoints));
  PlaceJointsFromWeights(*net, placed, 1);
  const MeshAnalysis pooled = net->PooledSubset(detected);
  const at::Tensor expected =
      0.5 * (WeightBoundaryCentroids(net->tree(), pooled.points, net->Skin(pooled)) -
             detected.keypoints).norm(2, -1)[0];  // (K,)
  const at::Tensor moved = (placed.keypoints - detected.keypoints).norm(2, -1)[0];
  const std::vector<int64_t> joints = WeightPlacedJoints(net->tree());
  for (int64_t j = 0; j < net->tree().num_joints(); ++j) {
    if (std::find(joints.begin(), joints.end(), j) != joints.end()) {
      EXPECT_NEAR(moved[j].item<double>(), expected[j].item<double>(), 1e-5) << j;
      EXPECT_GT(moved[j].item<double>(), 0.0) << j;
    } else {
      EXPECT_EQ(moved[j].item<double>(), 0.0) << j;
    }
  }
}

// A target's analysis has no per-point encoding; its pooled subset encodes those points
// as a source's analysis of the same mesh does, with the same global feature.
TEST(JointPlacement, PooledSubsetOfATargetEncodesAsASourceDoes) {
  torch::NoGradGuard no_grad;
  PoseTransferNet net = UntrainedHumanoidNet(6);
  const synth::Character c = synth::BuildCharacter(Humanoid24Tree(), "q", 5);
  const at::Tensor points = JointsToTensor(c.train.mesh.V).to(at::kFloat);
  ASSERT_GT(points.size(1), kPooledPoints);
  const MeshAnalysis source = net->Analyze(points);
  const MeshAnalysis target = net->Analyze(points, at::Tensor(), /*encode_points=*/false);
  ASSERT_FALSE(target.local.defined());
  const MeshAnalysis a = net->PooledSubset(source), b = net->PooledSubset(target);
  EXPECT_EQ(a.points.size(1), kPooledPoints);
  EXPECT_TRUE(a.points.equal(b.points));
  EXPECT_TRUE(at::allclose(a.local, b.local, 1e-5, 1e-6));
  EXPECT_TRUE(at::allclose(a.global, b.global, 1e-5, 1e-6));
  EXPECT_TRUE(at::allclose(net->Skin(a), net->Skin(b), 1e-5, 1e-6));
}

// A shipped model on generated characters it was not trained on, in sampled poses: the
// placed joints come closer to the rig's than the detector put them (mean distance).
TEST(JointPlacement, BringsAShippedModelsLimbJointsCloserToTheRig) {
  std::vector<std::unique_ptr<PoseTransferRunner>> runners;
  for (int rounds : {0, -1}) {
    absl::StatusOr<std::unique_ptr<PoseTransferRunner>> r = PoseTransferRunner::Load(
        POSETRANSFER_SOURCE_DIR "/models/humanoid/17", {.threads = 1, .joint_placement_rounds = rounds});
    ASSERT_TRUE(r.ok()) << r.status();
    runners.push_back(std::move(*r));
  }
  const KinematicTree& tree = Humanoid24Tree();
  const std::vector<int64_t> joints = WeightPlacedJoints(tree);
  double error[2] = {0, 0};
  const std::vector<testing::UnseenMesh> meshes =
      testing::UnseenPosedMeshes(tree, 4, 2, /*first_seed=*/900, /*pose_seed=*/77);
  for (const testing::UnseenMesh& posed : meshes) {
    // Detected (as a source), then placed (as a target, whose analysis skins only for this).
    for (int i = 0; i < 2; ++i) {
      absl::StatusOr<AnalysisResult> a = runners[i]->Analyze(
          posed.mesh, {}, i == 0 ? AnalysisRole::kSource : AnalysisRole::kTarget);
      ASSERT_TRUE(a.ok()) << a.status();
      for (int64_t j : joints) error[i] += (a->keypoints.row(j) - posed.joints.row(j)).norm();
    }
  }
  const double n = static_cast<double>(meshes.size() * joints.size());
  std::printf("placed joints' mean error: detected %.1f mm, placed %.1f mm\n",
              error[0] / n * 1000, error[1] / n * 1000);
  EXPECT_LT(error[1], 0.95 * error[0]);
}

TEST(JointPlacement, RunnerRefusesRoundsOutOfRange) {
  for (int rounds : {-2, kMaxJointPlacementRounds + 1}) {
    EXPECT_THAT(PoseTransferRunner::Load(POSETRANSFER_SOURCE_DIR "/models/humanoid/17",
                                         {.threads = 1, .joint_placement_rounds = rounds}),
                StatusIs(absl::StatusCode::kInvalidArgument, ::testing::HasSubstr("rounds")));
  }
}

}  // namespace
}  // namespace posetransfer::pipeline
