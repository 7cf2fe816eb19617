// The crop refiner: which points a crop takes, that it starts as the identity and learns,
// that it reads a mesh in the frame of its facing, and the training batch's dense samples.
#include <cmath>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <ATen/ATen.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <torch/nn.h>
#include <torch/optim/adam.h>

#include "pipeline/geometry/canonical_frame.h"
#include "pipeline/model/joint_placement.h"
#include "pipeline/model/pose_transfer_net.h"
#include "pipeline/model/transfer.h"
#include "pipeline/skeleton/standard_trees.h"
#include "pipeline/train/losses.h"
#include "pipeline/train/training_set.h"
#include "absl/strings/match.h"
#include "tests/testing/unseen_characters.h"

namespace posetransfer::pipeline {
namespace {

PoseTransferNet CropNet(uint64_t seed) {
  at::manual_seed(seed);
  PoseTransferNetOptions options{16, 32, 32};
  options.keypoint_crops = true;
  return PoseTransferNet(Humanoid24Tree(), options);
}

// Two unseen humanoid identities with three poses each, with their faces (the crop phase
// samples their surface densely).
TrainingSet TwoIdentities() {
  return testing::UnseenTrainingSet(Humanoid24Tree(), 2, 3, /*first_seed=*/60, /*pose_seed=*/5);
}

TEST(NearestToCentres, MatchesBruteForce) {
  at::manual_seed(1);
  const at::Tensor points = at::rand({2, 300, 3});
  const at::Tensor centres = at::rand({2, 5, 3});
  const at::Tensor found = NearestToCentres(points, centres, 7);
  ASSERT_EQ(found.sizes(), (at::IntArrayRef{2, 5, 7}));
  for (int64_t b = 0; b < 2; ++b) {
    for (int64_t k = 0; k < 5; ++k) {
      const at::Tensor d = (points[b] - centres[b][k]).square().sum(-1);
      const at::Tensor expected = std::get<1>(d.topk(7, -1, /*largest=*/false, /*sorted=*/true));
      EXPECT_TRUE(at::equal(found[b][k], expected)) << b << " " << k;
    }
  }
  // Fewer points than asked: every point, nearest first.
  EXPECT_EQ(NearestToCentres(points.narrow(1, 0, 4), centres, 7).size(-1), 4);
}

TEST(CropRefiner, StartsAsTheIdentityAndLearns) {
  PoseTransferNet net = CropNet(2);
  const at::Tensor dense = at::rand({2, 600, 3}) - 0.5;
  const at::Tensor keypoints = (at::rand({2, 24, 3}) - 0.5) * 0.8;
  const at::Tensor facing = at::tensor({1.0f, 0.0f, 0.6f, 0.8f}).view({2, 2});
  // Turned to face +Z and back: equal up to rounding.
  EXPECT_LT((net->CropRefinedKeypoints(dense, keypoints, facing) - keypoints).abs().max().item<double>(),
            1e-6);
  // Only the crop refiner's modules are in the new parameters.
  std::set<std::string> crop_modules;
  for (const auto& p : net->named_parameters()) {
    if (absl::StartsWith(p.key(), "keypoint_crop_")) crop_modules.insert(p.key().substr(0, p.key().find('.')));
  }
  EXPECT_EQ(crop_modules, (std::set<std::string>{"keypoint_crop_head", "keypoint_crop_near",
                                                  "keypoint_crop_wide"}));
  // A few steps towards keypoints 0.02 off move them there.
  const at::Tensor target = keypoints + 0.02;
  torch::optim::Adam adam(net->parameters(), 1e-2);
  auto error = [&] {
    return (net->CropRefinedKeypoints(dense, keypoints, facing) - target).square().mean();
  };
  const double before = error().item<double>();
  for (int step = 0; step < 30; ++step) {
    adam.zero_grad();
    error().backward();
    adam.step();
  }
  EXPECT_LT(error().item<double>(), 0.25 * before);
}

// The crops are read facing +Z: a mesh and its keypoints turned about +Y, with their facing,
// give the same corrections turned; given another facing, the answer differs.
TEST(CropRefiner, ReadsTheMeshInTheFrameOfItsFacing) {
  PoseTransferNet net = CropNet(3);
  {
    torch::NoGradGuard no_grad;
    for (auto& p : net->named_parameters()) {
      if (absl::StartsWith(p.key(), "keypoint_crop_head")) p.value().normal_(0.0, 0.3);
    }
  }
  const at::Tensor dense = at::rand({1, 800, 3}) - 0.5;
  const at::Tensor keypoints = (at::rand({1, 24, 3}) - 0.5) * 0.8;
  const at::Tensor facing = at::tensor({1.0f, 0.0f}).view({1, 2});
  const double yaw = 0.7;
  const at::Tensor turn = YawRotation(at::tensor({static_cast<float>(std::cos(yaw)),
                                                  static_cast<float>(std::sin(yaw))})
                                          .view({1, 2}));
  // Points turned by rows p R^T; the facing turned with them.
  const at::Tensor turned_facing = at::matmul(
      at::tensor({0.0f, 0.0f, 1.0f}).view({1, 1, 3}), turn.transpose(-1, -2));
  const at::Tensor facing_of_turned =
      at::stack({turned_facing[0][0][2], turned_facing[0][0][0]}).view({1, 2});
  const at::Tensor plain = net->CropRefinedKeypoints(dense, keypoints, facing);
  const at::Tensor turned =
      net->CropRefinedKeypoints(at::matmul(dense, turn.transpose(-1, -2)),
                                at::matmul(keypoints, turn.transpose(-1, -2)), facing_of_turned);
  EXPECT_GT((plain - keypoints).abs().max().item<double>(), 1e-3);
  EXPECT_LT((at::matmul(plain, turn.transpose(-1, -2)) - turned).abs().max().item<double>(), 1e-4);
  const at::Tensor other = net->CropRefinedKeypoints(
      dense, keypoints, at::tensor({0.0f, 1.0f}).view({1, 2}));
  EXPECT_GT((other - plain).abs().max().item<double>(), 1e-3);
}

// The batch's dense samples lie on the same meshes, in the same canonical frame, as its
// points; without them nothing is sampled.
TEST(SampleBatch, DenseSamplesShareTheMeshesFrame) {
  const TrainingSet set = TwoIdentities();
  AugmentOptions augment;
  augment.surface_fraction = 1.0;
  augment.dense_samples = 2048;
  std::mt19937_64 rng(7);
  const TrainingBatch batch = SampleBatch(set, 2, 256, augment, rng);
  for (int r = 0; r < 4; ++r) {
    ASSERT_TRUE(batch.dense[r].defined());
    ASSERT_EQ(batch.dense[r].sizes(), (at::IntArrayRef{2, 2048, 3}));
    // Every sparse point is near a dense one, and the two boxes agree.
    const at::Tensor d = at::cdist(batch.points[r], batch.dense[r]);
    EXPECT_LT(std::get<0>(d.min(-1)).max().item<double>(), 0.08) << r;
    const at::Tensor lo = std::get<0>(batch.dense[r].min(1)), hi = std::get<0>(batch.dense[r].max(1));
    EXPECT_LT((lo - std::get<0>(batch.points[r].min(1))).abs().max().item<double>(), 0.08);
    EXPECT_LT((hi - std::get<0>(batch.points[r].max(1))).abs().max().item<double>(), 0.08);
  }
  augment.dense_samples = 0;
  const TrainingBatch plain = SampleBatch(set, 2, 256, augment, rng);
  for (int r = 0; r < 4; ++r) EXPECT_FALSE(plain.dense[r].defined());
}

// A crop phase's batch: two quadruples of TwoIdentities, 256 points and 1,024 dense
// samples per mesh.
TrainingBatch CropPhaseBatch() {
  AugmentOptions augment;
  augment.dense_samples = 1024;
  std::mt19937_64 rng(9);
  return SampleBatch(TwoIdentities(), 2, 256, augment, rng);
}

// The crop phase's loss reads only the crop refiner: its gradients reach the crop modules
// and no other; an untrained refiner's loss is the noise's (3 x the mean variance).
TEST(Losses, CropPhaseTrainsTheCropRefinerAlone) {
  const TrainingBatch batch = CropPhaseBatch();
  PoseTransferNet net = CropNet(4);
  LossWeights weights;
  weights.crop_noise = 0.03;
  const StepLosses l = ComputeCropLosses(net, batch, weights);
  EXPECT_TRUE(at::equal(l.total, l.crop_keypoint));
  EXPECT_EQ(l.keypoint.item<double>(), 0.0);
  // sigma ~ U(0, s) per crop: E|n|^2 = 3 s^2 / 3 = s^2, up to sampling.
  EXPECT_NEAR(l.crop_keypoint.item<double>(), 0.03 * 0.03, 0.3 * 0.03 * 0.03);
  l.total.backward();
  for (const auto& p : net->named_parameters()) {
    const bool crop = absl::StartsWith(p.key(), "keypoint_crop_");
    const bool has_gradient = p.value().grad().defined() && p.value().grad().abs().sum().item<double>() > 0;
    // The head's last layer starts at zero, so only it gets a gradient at first.
    if (crop && absl::StartsWith(p.key(), "keypoint_crop_head.4")) {
      EXPECT_TRUE(has_gradient) << p.key();
    } else if (!crop) {
      EXPECT_FALSE(has_gradient) << p.key();
    }
  }
}

// With crop_detected_share 1 the crops are centred on the detector's placed keypoints, read
// as a runner reads them (eval mode, which the net leaves as it found it), so an untrained
// refiner's loss is the detector's own error, whatever the noise; with crop_rounds 2 each
// round starts from the last, and the identity's mean over the rounds is the same.
TEST(Losses, CropPhaseCanCentreTheCropsOnTheDetectorsKeypoints) {
  const TrainingBatch batch = CropPhaseBatch();
  PoseTransferNet net = CropNet(4);
  net->train();
  double detector_error = 0;
  {
    at::NoGradGuard no_grad;
    const EvalModeGuard eval_mode(net);
    for (int r = 0; r < 4; ++r) {
      MeshAnalysis m = net->Analyze(batch.points[r],
                                    FacingFromJoints(net->tree(), batch.keypoints[r]), false);
      PlaceJointsFromWeights(*net, m, net->joint_placement_rounds());
      detector_error += (m.keypoints - batch.keypoints[r]).square().sum(-1).mean().item<double>() / 4;
    }
  }
  LossWeights weights;
  weights.facing_jitter = 0;
  weights.crop_detected_share = 1;
  for (int rounds : {1, 2}) {
    weights.crop_rounds = rounds;
    for (double noise : {0.0, 0.05}) {
      weights.crop_noise = noise;
      const StepLosses l = ComputeCropLosses(net, batch, weights);
      EXPECT_NEAR(l.crop_keypoint.item<double>(), detector_error, 1e-6 * detector_error)
          << rounds << " " << noise;
      EXPECT_TRUE(net->is_training());
    }
  }
  // A trained refiner's second round reads the first's keypoints: the two rounds' mean
  // differs from one round.
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(1e-2));
  for (int step = 0; step < 20; ++step) {
    adam.zero_grad();
    ComputeCropLosses(net, batch, weights).total.backward();
    adam.step();
  }
  at::manual_seed(3);
  weights.crop_rounds = 1;
  const double one = ComputeCropLosses(net, batch, weights).crop_keypoint.item<double>();
  at::manual_seed(3);
  weights.crop_rounds = 2;
  const double two = ComputeCropLosses(net, batch, weights).crop_keypoint.item<double>();
  EXPECT_LT(one, detector_error);
  EXPECT_GT(std::abs(two - one), 1e-4 * one);
}

// With runner_keypoints the label and whole-model phases' transfers read each mesh's
// keypoints as a runner reads them (the detector in eval mode, joint placement, the crop
// refiner's rounds) and the twists read from those, while the keypoint term stays the
// detector's own; the detector keeps its gradient from the transfers, the crop refiner
// gets none.
TEST(Losses, RunnerKeypointsFeedTheTransfers) {
  const TrainingBatch batch = CropPhaseBatch();
  PoseTransferNet net = CropNet(5);
  {
    // A refiner that moves the keypoints (its last layer starts at zero).
    at::NoGradGuard no_grad;
    for (auto& p : net->named_parameters()) {
      if (absl::StartsWith(p.key(), "keypoint_crop_head.4")) p.value().normal_(0, 0.05);
    }
  }
  net->train();
  LossWeights weights;
  weights.facing_jitter = 0;
  const StepLosses plain = ComputeLosses(net, batch, weights);
  weights.runner_keypoints = true;
  const StepLosses runner = ComputeLosses(net, batch, weights);
  EXPECT_TRUE(net->is_training());
  EXPECT_FLOAT_EQ(runner.keypoint.item<float>(), plain.keypoint.item<float>());
  EXPECT_GT(std::abs(runner.self.item<double>() - plain.self.item<double>()),
            1e-3 * plain.self.item<double>());

  // The self term (A into B's pose) from readings made here.
  auto read = [&](int role, bool source) {
    const at::Tensor facing = FacingFromJoints(net->tree(), batch.keypoints[role]);
    at::Tensor keypoints;
    {
      at::NoGradGuard no_grad;
      const EvalModeGuard eval_mode(net);
      MeshAnalysis m = net->Analyze(batch.points[role], facing, false);
      PlaceJointsFromWeights(*net, m, net->joint_placement_rounds());
      for (int round = 0; round < net->keypoint_crop_rounds(); ++round) {
        m.keypoints = net->CropRefinedKeypoints(batch.dense[role], m.keypoints, facing);
      }
      keypoints = m.keypoints;
    }
    MeshAnalysis m = net->Analyze(batch.points[role], facing, source);
    m.keypoints = keypoints;
    m.twist = net->Twist(m.twist_global, keypoints);
    return m;
  };
  ASSERT_GT(net->keypoint_crop_rounds(), 0);
  const TransferResult self = TransferPose(net, read(0, true), read(1, false), at::Tensor());
  const double expected =
      (CenteredSquaredError(self.refined * batch.scale[0] + batch.center[0], batch.world[1]) /
       batch.scale[1].square().view({-1}))
          .mean()
          .item<double>();
  EXPECT_NEAR(runner.self.item<double>(), expected, 1e-5 * expected);

  // Only the self term: its gradient reaches the detector straight through the runner's
  // values, and nothing reaches the crop refiner, which ran without gradient.
  weights.keypoint = weights.skin = weights.cycle = weights.edge = weights.facing =
      weights.facing_check = 0;
  net->zero_grad();
  ComputeLosses(net, batch, weights).total.backward();
  bool detector_gradient = false;
  for (const auto& p : net->named_parameters()) {
    const bool has_gradient =
        p.value().grad().defined() && p.value().grad().abs().sum().item<double>() > 0;
    if (absl::StartsWith(p.key(), "keypoint_crop_")) {
      EXPECT_FALSE(has_gradient) << p.key();
    } else if (absl::StartsWith(p.key(), "keypoint_")) {
      detector_gradient = detector_gradient || has_gradient;
    }
  }
  EXPECT_TRUE(detector_gradient);
}

}  // namespace
}  // namespace posetransfer::pipeline
