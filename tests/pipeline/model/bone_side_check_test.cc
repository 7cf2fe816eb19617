// The bone-side check of skinning weights: which weights it drops and which it keeps, and
// the check in training (the batch's normals, the whole-model phase's transfers).
#include "pipeline/model/bone_side_check.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include "pipeline/inference/pose_transfer_runner.h"
#include "pipeline/model/pose_transfer_net.h"
#include "pipeline/model/transfer.h"
#include "pipeline/skeleton/standard_trees.h"
#include "pipeline/train/losses.h"
#include "pipeline/train/training_set.h"
#include "tests/testing/unseen_characters.h"

namespace posetransfer::pipeline {
namespace {

// A tube along +X (x in [0.1, 0.9], radius 0.05, outward normals) about left_hip's bone,
// and spine1's bone parallel to it at height `spine_y`. Every vertex weighs half on each.
struct Tube {
  at::Tensor points, normals, joints, weights;
  int hip, spine;
};

Tube MakeTube(double spine_y) {
  const KinematicTree& tree = Humanoid24Tree();
  const int64_t rings = 9, around = 16;
  const at::Tensor x = at::linspace(0.1, 0.9, rings).repeat_interleave(around);
  const at::Tensor angle = at::arange(around).repeat(rings) * (2 * M_PI / around);
  Tube t;
  t.normals = at::stack({at::zeros_like(angle), angle.cos(), angle.sin()}, -1)
                  .unsqueeze(0)
                  .to(at::kFloat);
  t.points = (at::stack({x, at::zeros_like(x), at::zeros_like(x)}, -1).unsqueeze(0) +
              0.05 * t.normals)
                 .to(at::kFloat);
  // Every joint far below; the two bones where the tube needs them.
  t.joints = at::zeros({1, tree.num_joints(), 3});
  t.joints.select(2, 1).fill_(-10.0);
  t.hip = tree.JointIndex("left_hip").value();
  t.spine = tree.JointIndex("spine1").value();
  t.joints[0][t.hip] = at::tensor({0.0f, 0.0f, 0.0f});
  t.joints[0][tree.JointIndex("left_knee").value()] = at::tensor({1.0f, 0.0f, 0.0f});
  t.joints[0][t.spine] = at::tensor({0.0f, static_cast<float>(spine_y), 0.0f});
  t.joints[0][tree.JointIndex("spine2").value()] =
      at::tensor({1.0f, static_cast<float>(spine_y), 0.0f});
  t.weights = at::zeros({1, rings * around, tree.num_joints()});
  t.weights.select(2, t.hip).fill_(0.5);
  t.weights.select(2, t.spine).fill_(0.5);
  return t;
}

// The spine's bone 0.15 above the tube's top: the vertices whose surface faces it give
// its weight to the hip; those on the far side and on the flanks keep both.
TEST(BoneSideCheck, DropsBonesOutsideTheSurface) {
  const Tube t = MakeTube(0.2);
  const at::Tensor checked =
      CheckBoneSides(Humanoid24Tree(), t.points, t.normals, t.joints, t.weights);
  ASSERT_EQ(checked.sizes(), t.weights.sizes());
  EXPECT_TRUE(at::allclose(checked.sum(-1), at::ones({1, t.points.size(1)})));
  int dropped = 0;
  for (int64_t v = 0; v < t.points.size(1); ++v) {
    const double ny = t.normals[0][v][1].item<double>();
    // The spine's nearest point lies 0.2 ny - 0.05 beyond the vertex's tangent plane.
    const double spine = checked[0][v][t.spine].item<double>();
    if (ny > 0.5) {
      EXPECT_EQ(spine, 0.0) << "vertex " << v;
      EXPECT_NEAR(checked[0][v][t.hip].item<double>(), 1.0, 1e-6);
      ++dropped;
    } else if (ny <= 0.0) {
      EXPECT_NEAR(spine, 0.5, 1e-6) << "vertex " << v;
    }
  }
  EXPECT_EQ(dropped, 9 * 5);  // 5 of each ring's 16 normals lean up by under 60 degrees
}

// A bone just outside a thin limb (here 0.01 beyond its top, under kBoneSideDistance) is
// one the detector placed a little off the limb's axis: kept.
TEST(BoneSideCheck, KeepsBonesJustOutside) {
  const Tube t = MakeTube(0.05 + 0.01);
  EXPECT_TRUE(at::equal(
      CheckBoneSides(Humanoid24Tree(), t.points, t.normals, t.joints, t.weights), t.weights));
}

// Vertices without a normal, and vertices that would keep under kBoneSideMinKept of their
// weight (those facing the spine's bone, which weighs 0.99 on them), keep their weights
// as they were.
TEST(BoneSideCheck, LeavesVerticesItCannotJudge) {
  Tube t = MakeTube(0.2);
  t.normals.zero_();
  EXPECT_TRUE(at::equal(
      CheckBoneSides(Humanoid24Tree(), t.points, t.normals, t.joints, t.weights), t.weights));
  t = MakeTube(0.2);
  t.weights.select(2, t.hip).fill_(0.01);
  t.weights.select(2, t.spine).fill_(0.99);
  const at::Tensor checked =
      CheckBoneSides(Humanoid24Tree(), t.points, t.normals, t.joints, t.weights);
  const at::Tensor facing = t.normals.select(2, 1).squeeze(0) > 0.5;
  EXPECT_TRUE(at::allclose(checked[0].index({facing}), t.weights[0].index({facing})));
}

// A shipped model on posed quadrupeds it has not seen: with the check, the weights still
// sum to 1 and come closer to the rig's (mean half-L1).
TEST(BoneSideCheck, BringsAShippedModelsWeightsCloserToTheRig) {
  std::vector<std::unique_ptr<PoseTransferRunner>> runners;
  for (bool check : {false, true}) {
    absl::StatusOr<std::unique_ptr<PoseTransferRunner>> r = PoseTransferRunner::Load(
        POSETRANSFER_SOURCE_DIR "/models/quadruped/19", {.threads = 1, .bone_side_check = check});
    ASSERT_TRUE(r.ok()) << r.status();
    runners.push_back(std::move(*r));
  }
  double error[2] = {0, 0};
  int64_t changed = 0, vertices = 0;
  const std::vector<testing::UnseenMesh> meshes = testing::UnseenPosedMeshes(
      Quadruped26Tree(), 3, 3, /*first_seed=*/910, /*pose_seed=*/78);
  for (const testing::UnseenMesh& posed : meshes) {
    AttributeValues w[2];
    for (int i = 0; i < 2; ++i) {
      absl::StatusOr<AnalysisResult> a = runners[i]->Analyze(posed.mesh, {});
      ASSERT_TRUE(a.ok()) << a.status();
      w[i] = a->weights;
      error[i] += 0.5 * (w[i] - posed.weights).cwiseAbs().sum();
    }
    EXPECT_LT((w[1].rowwise().sum().array() - 1).abs().maxCoeff(), 1e-4f);
    EXPECT_GE(w[1].minCoeff(), 0.0f);
    changed += ((w[1] - w[0]).cwiseAbs().rowwise().maxCoeff().array() > 1e-5f).count();
    vertices += w[0].rows();
  }
  std::printf("weights from the rig's: %.4f unchecked, %.4f checked (%lld of %lld vertices)\n",
              error[0] / vertices, error[1] / vertices, static_cast<long long>(changed),
              static_cast<long long>(vertices));
  EXPECT_GT(changed, 0);
  EXPECT_LT(error[1], error[0]);
}

// Two unseen humanoid identities in three poses each, with their faces.
TrainingSet PosedIdentities() {
  return testing::UnseenTrainingSet(Humanoid24Tree(), 2, 3, /*first_seed=*/70, /*pose_seed=*/6);
}

// A batch's normals are unit rows that face out of their bodies (a point's nearest
// neighbours lie behind most points), turned with the points; asking for them draws nothing from
// the rng, so the points are the same as without them.
TEST(SampleBatch, NormalsFaceOutOfTheMeshesAsRead) {
  const TrainingSet set = PosedIdentities();
  AugmentOptions augment;  // half the identities on their surface, half on their vertices
  augment.normals = true;
  std::mt19937_64 rng(11), same(11);
  const TrainingBatch batch = SampleBatch(set, 2, 256, augment, rng);
  augment.normals = false;
  const TrainingBatch plain = SampleBatch(set, 2, 256, augment, same);
  for (int r = 0; r < 4; ++r) {
    ASSERT_TRUE(batch.normals[r].defined());
    EXPECT_FALSE(plain.normals[r].defined());
    EXPECT_TRUE(at::equal(batch.points[r], plain.points[r])) << r;
    ASSERT_EQ(batch.normals[r].sizes(), batch.points[r].sizes());
    EXPECT_LT((batch.normals[r].norm(2, -1) - 1).abs().max().item<double>(), 1e-4) << r;
    // Most of a body's surface is convex: a point's nearest neighbours lie behind it.
    const at::Tensor& p = batch.points[r];
    const at::Tensor near = std::get<1>(at::cdist(p, p).topk(9, -1, /*largest=*/false));
    const at::Tensor centres =
        at::stack({p[0].index_select(0, near[0].flatten()), p[1].index_select(0, near[1].flatten())})
            .view({2, p.size(1), 9, 3})
            .mean(2);
    const double behind =
        ((centres - p) * batch.normals[r]).sum(-1).lt(0).to(at::kFloat).mean().item<double>();
    EXPECT_GT(behind, 0.8) << r;
  }
}

// With LossWeights::bone_side_check the whole-model phase skins each source with its
// checked weights: the labelled self term is the transfer of A (its labels, its checked
// weights) into B's labels, and it differs from the unchecked one.
TEST(Losses, BoneSideCheckSkinsTheSources) {
  AugmentOptions augment;
  augment.normals = true;
  std::mt19937_64 rng(13);
  const TrainingBatch batch = SampleBatch(PosedIdentities(), 2, 256, augment, rng);
  at::manual_seed(14);
  PoseTransferNet net(Humanoid24Tree(), PoseTransferNetOptions{16, 32, 32});
  net->train();
  LossWeights weights;
  weights.facing_jitter = 0;
  weights.labelled_self = 1;
  const StepLosses plain = ComputeLosses(net, batch, weights);
  weights.bone_side_check = true;
  const StepLosses checked = ComputeLosses(net, batch, weights);
  EXPECT_FLOAT_EQ(checked.keypoint.item<float>(), plain.keypoint.item<float>());
  EXPECT_FLOAT_EQ(checked.skin.item<float>(), plain.skin.item<float>());

  auto labelled = [&](int role) {
    const at::Tensor facing = FacingFromJoints(net->tree(), batch.keypoints[role]);
    MeshAnalysis m = net->Analyze(batch.points[role], facing, /*encode_points=*/role == 0);
    m.keypoints = batch.keypoints[role];
    m.twist = net->Twist(m.twist_global, m.keypoints);
    return m;
  };
  const MeshAnalysis a = labelled(0);
  const at::Tensor w = CheckBoneSides(net->tree(), batch.points[0], batch.normals[0],
                                      a.keypoints, net->Skin(a));
  const at::Tensor refined = TransferPose(net, a, labelled(1), w).refined;
  const double expected =
      (CenteredSquaredError(refined * batch.scale[0] + batch.center[0], batch.world[1]) /
       batch.scale[1].square().view({-1}))
          .mean()
          .item<double>();
  EXPECT_NEAR(checked.labelled_self.item<double>(), expected, 1e-5 * expected);
  const double unchecked = plain.labelled_self.item<double>();
  EXPECT_GT(std::abs(checked.labelled_self.item<double>() - unchecked), 1e-3 * unchecked);
  EXPECT_TRUE(checked.total.isfinite().item<bool>());

  // A batch without normals is refused, not read.
  augment.normals = false;
  const TrainingBatch without = SampleBatch(PosedIdentities(), 2, 256, augment, rng);
  EXPECT_THROW(ComputeLosses(net, without, weights), c10::Error);
}

}  // namespace
}  // namespace posetransfer::pipeline
