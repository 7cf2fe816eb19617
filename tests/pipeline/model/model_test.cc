// The learned pipeline's building blocks: pseudo labels, gradients through every network,
// the model repository and the inference runner.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <string>
#include <utility>

#include <ATen/ATen.h>
#include <gmock/gmock.h>
#include <nlohmann/json.hpp>
#include <gtest/gtest.h>
#include <torch/nn.h>
#include <torch/optim/sgd.h>

#include "pipeline/codec/mesh_file.h"
#include "pipeline/eval/evaluate.h"
#include "pipeline/eval/oracle_transfer.h"
#include "pipeline/kinematics/forward_kinematics.h"
#include "pipeline/kinematics/inverse_kinematics.h"
#include "pipeline/kinematics/linear_blend_skinning.h"
#include "pipeline/kinematics/tensor_convert.h"
#include "pipeline/kinematics/twist_references.h"
#include "pipeline/geometry/canonical_frame.h"
#include "pipeline/geometry/pose_metrics.h"
#include "pipeline/inference/transfer_with_network.h"
#include "pipeline/inference/pose_transfer_runner.h"
#include "pipeline/model/model_repository.h"
#include "pipeline/model/pose_transfer_net.h"
#include "pipeline/model/surface_fit.h"
#include "pipeline/skeleton/standard_trees.h"
#include "pipeline/synth/character.h"
#include "pipeline/synth/pose_mesh.h"
#include "pipeline/synth/poses.h"
#include "pipeline/synth/dataset_writer.h"
#include "pipeline/train/losses.h"
#include "pipeline/train/trainer.h"
#include "pipeline/train/training_set.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "pipeline/common/file_io.h"
#include "pipeline/common/file_lock.h"
#include "pipeline/common/status_macros.h"
#include "tests/testing/status_matchers.h"
#include "tests/testing/test_meshes.h"

namespace posetransfer::pipeline {
namespace {

using ::posetransfer::testing::IsOk;
using ::posetransfer::testing::StatusIs;

// Two humanoid identities with three poses each, posed by the generator; with their
// faces (so that they can be sampled on their surface) when `with_faces`.
TrainingSet SmallTrainingSet(bool with_faces = false) {
  TrainingSet set;
  set.tree = "humanoid-24";
  const KinematicTree& tree = Humanoid24Tree();
  std::mt19937_64 rng(3);
  for (int i = 0; i < 2; ++i) {
    const synth::Character c = synth::BuildCharacter(tree, "t", 40 + i);
    TrainingIdentity id;
    id.id = "t" + std::to_string(i);
    if (with_faces) id.faces = c.train.mesh.F;
    for (int p = 0; p < 3; ++p) {
      const synth::PosedMesh posed = synth::PoseRestMesh(
          tree, c.rest_joints, c.train.mesh.V, c.train.weights, synth::SamplePose(tree, rng));
      id.poses.push_back(posed.V);
      id.keypoints.push_back(posed.joints);
    }
    set.identities.push_back(std::move(id));
  }
  return set;
}

std::string TempDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("pt_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  return dir.string();
}

TEST(GmmPseudoLabels, RowsSumToOneAndFavourTheNearestBone) {
  const KinematicTree& tree = Humanoid24Tree();
  at::Generator gen = at::detail::createCPUGenerator(1);
  const at::Tensor joints = at::randn({2, 24, 3}, gen);
  const at::Tensor points = at::randn({2, 300, 3}, gen);
  const at::Tensor w = GmmPseudoLabels(tree, points, joints, 3.0);
  EXPECT_LT((w.sum(-1) - 1).abs().max().item<float>(), 1e-5f);
  EXPECT_GE(w.min().item<float>(), 0.0f);
  const at::Tensor nearest = BoneDistances(tree, points, joints).argmin(-1);
  // The nearest bone has the largest weight wherever its radius is not unusually large;
  // most points agree.
  EXPECT_GT((w.argmax(-1) == nearest).to(at::kFloat).mean().item<float>(), 0.5f);
}

// max_tilt leans whole bodies (the spine, pelvis to neck, leaves +Y) and moves the
// keypoint labels with the points: every label stays inside its points' bounds.
TEST(SampleBatch, TiltLeansBodiesWithTheirLabels) {
  const TrainingSet set = SmallTrainingSet();
  const KinematicTree& tree = Humanoid24Tree();
  const int64_t pelvis = *tree.JointIndex("pelvis"), neck = *tree.JointIndex("neck");
  // Largest angle (degrees) between a spine and +Y over the batch's meshes.
  auto max_lean = [&](const TrainingBatch& batch) {
    double most = 0;
    for (int r = 0; r < 4; ++r) {
      const at::Tensor spine = batch.keypoints[r].select(1, neck) - batch.keypoints[r].select(1, pelvis);
      const at::Tensor cos_y = spine.select(-1, 1) / spine.norm(2, -1);
      most = std::max(most, at::acos(cos_y.clamp(-1, 1)).max().item<double>() * 180 / M_PI);
    }
    return most;
  };
  std::mt19937_64 rng(3);
  const double upright = max_lean(SampleBatch(set, 16, 256, {}, rng));
  AugmentOptions tilted;
  tilted.max_tilt_degrees = 90;
  const TrainingBatch batch = SampleBatch(set, 16, 256, tilted, rng);
  const double leaning = max_lean(batch);
  RecordProperty("upright_degrees", std::to_string(upright));
  RecordProperty("leaning_degrees", std::to_string(leaning));
  EXPECT_LT(upright, 30.0);
  EXPECT_GT(leaning, 60.0);
  for (int r = 0; r < 4; ++r) {
    const at::Tensor lo = std::get<0>(batch.points[r].min(1, true)) - 0.05;
    const at::Tensor hi = std::get<0>(batch.points[r].max(1, true)) + 0.05;
    EXPECT_TRUE(((batch.keypoints[r] >= lo) & (batch.keypoints[r] <= hi)).all().item<bool>()) << r;
  }
}

// pitch_share leans bodies forwards and backwards about their own left-right axis: the
// spine leaves +Y along the labelled facing (towards the front or the back, not
// sideways), the hips' axis stays level (no body is rolled onto its side), and the labels
// move with the points.
TEST(SampleBatch, PitchLeansBodiesAboutTheirSideAxis) {
  const TrainingSet set = SmallTrainingSet();
  const KinematicTree& tree = Humanoid24Tree();
  const int64_t pelvis = *tree.JointIndex("pelvis"), neck = *tree.JointIndex("neck");
  const int64_t left_hip = *tree.JointIndex("left_hip"), right_hip = *tree.JointIndex("right_hip");
  AugmentOptions pitched;
  pitched.pitch_share = 1;
  pitched.max_pitch_degrees = 90;
  std::mt19937_64 rng(4);
  const TrainingBatch batch = SampleBatch(set, 16, 256, pitched, rng);
  double most_lean = 0, most_hip_height = 0;
  for (int r = 0; r < 4; ++r) {
    const at::Tensor& k = batch.keypoints[r];
    const at::Tensor spine = k.select(1, neck) - k.select(1, pelvis);
    const at::Tensor cos_y = spine.select(-1, 1) / spine.norm(2, -1);
    most_lean = std::max(most_lean, at::acos(cos_y.clamp(-1, 1)).max().item<double>() * 180 / M_PI);
    // The hips' axis stays as level as the pose holds it (the pitch turns about it).
    const at::Tensor across = k.select(1, left_hip) - k.select(1, right_hip);
    most_hip_height = std::max(
        most_hip_height,
        (across.select(-1, 1).abs() / across.norm(2, -1)).max().item<double>());
    // The spine leans along the facing: its floor part is (anti)parallel to it.
    const at::Tensor facing = FacingFromJoints(tree, k);  // (cos, sin): forward (sin, 0, cos)
    const at::Tensor side = spine.select(-1, 0) * facing.select(-1, 0) -
                            spine.select(-1, 2) * facing.select(-1, 1);
    EXPECT_LT((side.abs() / spine.norm(2, -1)).max().item<float>(), 0.35f) << r;
    const at::Tensor lo = std::get<0>(batch.points[r].min(1, true)) - 0.05;
    const at::Tensor hi = std::get<0>(batch.points[r].max(1, true)) + 0.05;
    EXPECT_TRUE(((k >= lo) & (k <= hi)).all().item<bool>()) << r;
  }
  RecordProperty("leaning_degrees", std::to_string(most_lean));
  EXPECT_GT(most_lean, 60.0);
  EXPECT_LT(most_hip_height, 0.35);
}

// Augmentation by a turn about +Y alone (no noise, no anisotropy): distances, and heights
// in TrainingBatch::world, are the pose's.
AugmentOptions UnscaledNoiseless(double surface_fraction) {
  AugmentOptions a;
  a.noise = 0;
  a.max_anisotropy = 0;
  a.surface_fraction = surface_fraction;
  return a;
}

// Share of role A's points (of a humanoid-24 batch) above its pelvis keypoint.
double ShareAbovePelvis(const TrainingBatch& b) {
  const int64_t pelvis = *Humanoid24Tree().JointIndex("pelvis");
  return (b.points[0].select(-1, 1) > b.keypoints[0].select(1, pelvis).select(-1, 1).unsqueeze(1))
      .to(at::kFloat)
      .mean()
      .item<double>();
}

// head_cut leaves out the head, sampled as vertices or on the surface; its label stays.
// The cut is measured on the first pose of each identity (roles A and C) and kept for the
// second (B, D), where the head's border may have moved a little.
TEST(SampleBatch, HeadCutLeavesOutTheHead) {
  const TrainingSet set = SmallTrainingSet(/*with_faces=*/true);
  const KinematicTree& tree = Humanoid24Tree();
  const int64_t neck = *tree.JointIndex("neck"), head = *tree.JointIndex("head");
  // Points of role r within half a neck-to-head bone of the head joint and nearer to it
  // than to any other joint (not a hand held to the face).
  auto near_head = [&](const TrainingBatch& batch, int r) {
    const at::Tensor d = at::cdist(batch.points[r], batch.keypoints[r]);  // (B, P, K)
    const at::Tensor bone =
        (batch.keypoints[r].select(1, head) - batch.keypoints[r].select(1, neck)).norm(2, -1);
    return ((d.select(2, head) < 0.5 * bone.unsqueeze(1)) & (d.argmin(2) == head))
        .sum()
        .item<int64_t>();
  };
  for (const double surface_fraction : {0.0, 1.0}) {
    const AugmentOptions with_head = UnscaledNoiseless(surface_fraction);
    AugmentOptions headless = with_head;
    headless.head_cut = 1;
    std::mt19937_64 rng(5);
    const TrainingBatch full = SampleBatch(set, 8, 256, with_head, rng);
    const TrainingBatch batch = SampleBatch(set, 8, 256, headless, rng);
    // The rest of the body stays: as large a share of the points above the pelvis.
    EXPECT_GT(ShareAbovePelvis(batch), 0.7 * ShareAbovePelvis(full)) << surface_fraction;
    for (int r = 0; r < 4; ++r) {
      const int64_t seen = near_head(full, r), left = near_head(batch, r);
      EXPECT_GT(seen, 5) << surface_fraction << " " << r;
      if (r == 0 || r == 2) {
        EXPECT_EQ(left, 0) << surface_fraction << " " << r;
      } else {
        EXPECT_LT(left * 5, seen) << surface_fraction << " " << r;
      }
    }
    EXPECT_EQ(batch.points[0].size(1), 256);
    EXPECT_TRUE(at::isfinite(batch.keypoints[0]).all().item<bool>());
  }
}

// lower_crop keeps only the points below a plane across the measured pose at 0.4-0.9 of
// its height: exactly, for vertex subsets (matched back to the pose they came from), and
// as a far smaller share above the pelvis for surface samples. The labels stay whole.
TEST(SampleBatch, LowerCropKeepsTheBodyBelowACut) {
  const TrainingSet set = SmallTrainingSet(/*with_faces=*/true);
  const KinematicTree& tree = Humanoid24Tree();
  for (const double surface_fraction : {0.0, 1.0}) {
    const AugmentOptions whole = UnscaledNoiseless(surface_fraction);
    AugmentOptions cropped = whole;
    cropped.lower_crop = 1;
    std::mt19937_64 rng(9);
    const TrainingBatch full = SampleBatch(set, 8, 256, whole, rng);
    const TrainingBatch batch = SampleBatch(set, 8, 256, cropped, rng);
    ASSERT_EQ(batch.points[0].size(1), 256);
    EXPECT_LT(ShareAbovePelvis(batch), 0.6 * ShareAbovePelvis(full)) << surface_fraction;
    EXPECT_EQ(batch.keypoints[0].size(1), tree.num_joints());
    if (surface_fraction > 0) continue;
    for (const int r : {0, 2}) {
      for (int64_t b = 0; b < 8; ++b) {
        const at::Tensor world = batch.world[r][b];  // (P, 3)
        const float first_y = world[0][1].item<float>();
        bool matched = false;
        for (const TrainingIdentity& id : set.identities) {
          for (const Vertices& pose : id.poses) {
            const float low = pose.col(1).minCoeff(), high = pose.col(1).maxCoeff();
            // The pose whose heights these are: its lowest and highest kept points.
            if ((pose.col(1).array() - first_y).abs().minCoeff() > 1e-6f) continue;
            const float top = world.select(1, 1).max().item<float>();
            const float bottom = world.select(1, 1).min().item<float>();
            if (bottom < low - 1e-5f || top > high + 1e-5f) continue;
            matched = true;
            EXPECT_LE(top, low + 0.9f * (high - low) + 1e-5f) << r << " " << b;
          }
        }
        EXPECT_TRUE(matched) << r << " " << b;
      }
    }
  }
}

// The summed |gradient| of each of the net's modules (0 where no gradient reached it).
std::map<std::string, double> GradientPerModule(PoseTransferNet& net) {
  std::map<std::string, double> norms;
  for (const auto& named : net->named_children()) {
    double& norm = norms[named.key()];
    for (const auto& p : named.value()->parameters()) {
      if (p.grad().defined()) norm += p.grad().abs().sum().item<double>();
    }
  }
  return norms;
}

TEST(Losses, GradientsReachEveryNetwork) {
  const TrainingSet set = SmallTrainingSet();
  std::mt19937_64 rng(1);
  const TrainingBatch batch = SampleBatch(set, 2, 128, {}, rng);
  PoseTransferNetOptions options{16, 32, 32};
  options.keypoint_refinement = true;
  options.keypoint_context_layers = 1;
  options.facing_check = true;
  PoseTransferNet net(Humanoid24Tree(), options);
  torch::optim::SGD sgd(net->parameters(), 0.01);
  // The refiners' last layers start at zero, so their inner layers see gradient from the
  // second step on: take one step first.
  for (int step = 0; step < 2; ++step) {
    sgd.zero_grad();
    const StepLosses l = ComputeLosses(net, batch, {});
    ASSERT_TRUE(std::isfinite(l.total.item<double>()));
    EXPECT_GT(l.coarse_keypoint.item<double>(), 0.0);
    EXPECT_GT(l.facing_check.item<double>(), 0.0);
    l.total.backward();
    if (step == 0) sgd.step();
  }
  for (const auto& p : net->named_parameters()) {
    ASSERT_TRUE(p.value().grad().defined()) << p.key();
  }
  for (const auto& [name, norm] : GradientPerModule(net)) EXPECT_GT(norm, 0.0) << name;
}

// The self term from the labelled keypoints joins the total with its weight (0 by
// default: then it is zero) and trains what follows the keypoints (skinning, twist,
// refinement and their encoder), never the detector or the facing network.
TEST(Losses, LabelledSelfTermTrainsWhatFollowsTheKeypointsOnly) {
  const TrainingSet set = SmallTrainingSet();
  std::mt19937_64 rng(3);
  const TrainingBatch batch = SampleBatch(set, 2, 128, {}, rng);
  PoseTransferNetOptions options{16, 32, 32};
  options.keypoint_refinement = true;
  options.facing_check = true;
  PoseTransferNet net(Humanoid24Tree(), options);
  const StepLosses plain = ComputeLosses(net, batch, {});
  EXPECT_EQ(plain.labelled_self.item<double>(), 0.0);
  LossWeights weights;
  weights.labelled_self = 3.0;
  const StepLosses l = ComputeLosses(net, batch, weights);
  const double labelled = l.labelled_self.item<double>();
  ASSERT_TRUE(std::isfinite(labelled));
  EXPECT_GT(labelled, 0.0);
  EXPECT_NEAR(l.total.item<double>(), plain.total.item<double>() + 3.0 * labelled,
              1e-5 * plain.total.item<double>());
  EXPECT_NEAR(l.self.item<double>(), plain.self.item<double>(), 1e-9);
  l.labelled_self.backward();
  const std::set<std::string> trained = {"local_encoder", "global_encoder", "skin_head",
                                         "twist_head", "refine_head"};
  for (const auto& [name, norm] : GradientPerModule(net)) {
    if (trained.count(name)) {
      EXPECT_GT(norm, 0.0) << name;
    } else {
      EXPECT_EQ(norm, 0.0) << name;
    }
  }
}

// The front/back check learns from the detector's feature without changing the detector:
// its loss sends gradient to its own head only.
TEST(Losses, FacingCheckLeavesTheDetectorAlone) {
  const TrainingSet set = SmallTrainingSet();
  std::mt19937_64 rng(2);
  const TrainingBatch batch = SampleBatch(set, 2, 128, {}, rng);
  PoseTransferNetOptions options{16, 32, 32};
  options.facing_check = true;
  PoseTransferNet net(Humanoid24Tree(), options);
  const StepLosses l = ComputeLabelLosses(net, batch, {});
  // An untrained head scores about 0: the cross-entropy of a coin toss.
  EXPECT_NEAR(l.facing_check.item<double>(), std::log(2.0), 0.2);
  l.facing_check.backward();
  for (const auto& [name, norm] : GradientPerModule(net)) {
    if (name == "facing_check_head") {
      EXPECT_GT(norm, 0.0);
    } else {
      EXPECT_EQ(norm, 0.0) << name;
    }
  }
}

// Outside training, an estimated facing that the check rejects is turned round, and the
// keypoints are those detected with the turned facing; a given facing stays as it is.
TEST(PoseTransferNet, FacingCheckTurnsARejectedEstimateRound) {
  PoseTransferNetOptions options{16, 32, 32};
  options.facing_points = 32;
  options.facing_check = true;
  PoseTransferNet net(Humanoid24Tree(), options);
  net->eval();
  torch::NoGradGuard no_grad;
  const at::Tensor points = at::rand({2, 200, 3}) - 0.5;
  auto last = net->named_modules()["facing_check_head"]
                  ->as<torch::nn::Sequential>()
                  ->ptr<torch::nn::LinearImpl>(2);
  auto check_says = [&](double logit) {
    last->weight.zero_();
    last->bias.fill_(logit);
  };
  check_says(5.0);
  const MeshAnalysis kept = net->Analyze(points);
  EXPECT_TRUE((kept.facing_check > 0).all().item<bool>());
  check_says(-5.0);
  const MeshAnalysis turned = net->Analyze(points);
  EXPECT_LT((turned.facing + kept.facing).abs().max().item<double>(), 1e-6);
  const MeshAnalysis with_turned = net->Analyze(points, -kept.facing);
  EXPECT_LT((turned.keypoints - with_turned.keypoints).abs().max().item<double>(), 1e-6);
  EXPECT_GT((turned.keypoints - kept.keypoints).abs().max().item<double>(), 1e-4);
  EXPECT_TRUE(with_turned.facing.equal(-kept.facing));  // given: not turned again

  options.keypoint_neighbours = 0;  // the check reads the detector's own encoder
  EXPECT_THAT(options.Validate(), StatusIs(absl::StatusCode::kInvalidArgument));
}

// The second detector stage starts as the identity on the first stage's keypoints and
// learns a correction of them; without the option there is one stage.
TEST(PoseTransferNet, KeypointRefinementStartsAsTheIdentity) {
  const at::Tensor points = at::rand({2, 200, 3}) - 0.5;
  const at::Tensor facing = at::tensor({1.0f, 0.0f, 0.6f, 0.8f}).view({2, 2});
  PoseTransferNet plain(Humanoid24Tree(), PoseTransferNetOptions{16, 32, 32});
  EXPECT_FALSE(plain->Analyze(points, facing).coarse_keypoints.defined());

  PoseTransferNetOptions options{16, 32, 32};
  options.keypoint_refinement = true;
  PoseTransferNet net(Humanoid24Tree(), options);
  const MeshAnalysis before = net->Analyze(points, facing);
  ASSERT_TRUE(before.coarse_keypoints.defined());
  ASSERT_EQ(before.keypoints.sizes(), before.coarse_keypoints.sizes());
  EXPECT_LT((before.keypoints - before.coarse_keypoints).abs().max().item<double>(), 1e-6);
  // A few steps on the final keypoints against a target move them off the first stage's.
  torch::optim::SGD sgd(net->parameters(), 0.05);
  const at::Tensor target = before.keypoints.detach() + 0.05;
  for (int step = 0; step < 3; ++step) {
    sgd.zero_grad();
    (net->Analyze(points, facing).keypoints - target).square().sum().backward();
    sgd.step();
  }
  const MeshAnalysis after = net->Analyze(points, facing);
  EXPECT_GT((after.keypoints - after.coarse_keypoints).abs().max().item<double>(), 1e-4);
}

// Context layers added to a detector start adding nothing (a model given them with
// --init_from starts as it was) and then learn.
TEST(PoseTransferNet, KeypointContextLayersStartAsTheIdentity) {
  torch::manual_seed(3);
  const at::Tensor points = at::rand({2, 200, 3}) - 0.5;
  const at::Tensor facing = at::tensor({1.0f, 0.0f, 0.6f, 0.8f}).view({2, 2});
  PoseTransferNet plain(Humanoid24Tree(), PoseTransferNetOptions{16, 32, 32});
  PoseTransferNetOptions options{16, 32, 32};
  options.keypoint_context_layers = 2;
  PoseTransferNet net(Humanoid24Tree(), options);
  {
    torch::NoGradGuard no_grad;
    const auto from = plain->named_parameters();
    int copied = 0;
    for (auto& p : net->named_parameters()) {
      if (const at::Tensor* source = from.find(p.key())) {
        p.value().copy_(*source);
        ++copied;
      }
    }
    EXPECT_EQ(copied, static_cast<int>(from.size()));
    EXPECT_EQ(net->named_parameters().size(), from.size() + 2 * 4);  // 2 layers of 2 Linear
  }
  const at::Tensor expected = plain->Analyze(points, facing).keypoints;
  EXPECT_LT((net->Analyze(points, facing).keypoints - expected).abs().max().item<double>(), 1e-6);
  torch::optim::SGD sgd(net->parameters(), 0.05);
  const at::Tensor target = expected.detach() + 0.05;
  for (int step = 0; step < 3; ++step) {
    sgd.zero_grad();
    (net->Analyze(points, facing).keypoints - target).square().sum().backward();
    sgd.step();
  }
  const at::Tensor last = net->named_parameters()["keypoint_context1.2.weight"];
  EXPECT_GT(last.abs().max().item<double>(), 0.0);
  EXPECT_GT((net->Analyze(points, facing).keypoints - expected).abs().max().item<double>(), 1e-4);
}

TEST(PoseTransferNet, FeatureNeighboursMatchBruteForce) {
  torch::manual_seed(5);
  const at::Tensor features = at::rand({2, 150, 20});
  const at::Tensor found = FeatureNeighbours(features, 6);
  ASSERT_EQ(found.sizes(), (std::vector<int64_t>{2, 150, 6}));
  const at::Tensor f = features.to(at::kDouble);
  const at::Tensor expected = std::get<1>(at::cdist(f, f).sort(-1)).narrow(-1, 1, 6);
  EXPECT_TRUE(found.equal(expected));
  EXPECT_THROW(FeatureNeighbours(features.narrow(1, 0, 6), 6), c10::Error);  // k < N
}

// The refiner deforms a mesh without moving it, whatever its weights (trained models, whose
// losses are blind to a shift of the whole result, had moved results by about their own
// size).
TEST(PoseTransferNet, RefinementOffsetsHaveZeroMeanPerMesh) {
  PoseTransferNet net(Humanoid24Tree(), PoseTransferNetOptions{16, 32, 32});
  torch::NoGradGuard no_grad;
  for (auto& p : net->named_parameters()) {
    if (p.key().rfind("refine", 0) == 0) p.value().normal_(0.0, 0.3);
  }
  const at::Tensor points = at::rand({2, 200, 3}) - 0.5;
  const at::Tensor facing = at::tensor({1.0f, 0.0f, 0.6f, 0.8f}).view({2, 2});
  const at::Tensor offsets = net->Refine(net->Analyze(points, facing), points * 1.1);
  EXPECT_GT(offsets.abs().max().item<double>(), 0.1);
  EXPECT_LT(offsets.mean(1).abs().max().item<double>(), 1e-5);
}

// Per-mesh features enter the first layer once per mesh; the result is the plain MLP on the
// concatenation, per-point parts before, between and after the per-mesh ones.
TEST(PoseTransferNet, MeshFeaturesActOncePerMeshLikeTheirConcatenation) {
  torch::nn::Sequential mlp(torch::nn::Linear(3 + 4 + 2 + 5, 8), torch::nn::GELU(),
                            torch::nn::Linear(8, 6));
  const at::Tensor a = at::randn({2, 7, 3}), g = at::randn({2, 4}), d = at::randn({2, 7, 2}),
                   h = at::randn({2, 5});
  const at::Tensor plain = mlp->forward(
      at::cat({a, g.unsqueeze(1).expand({2, 7, 4}), d, h.unsqueeze(1).expand({2, 7, 5})}, -1));
  const at::Tensor split = ForwardWithMeshFeatures(mlp, {a, g, d, h});
  ASSERT_EQ(split.sizes(), plain.sizes());
  EXPECT_LT((split - plain).abs().max().item<double>(), 1e-5);
  const at::Tensor rest = at::randn({2, 7, 9});  // per-point parts alone
  EXPECT_LT((ForwardWithMeshFeatures(mlp, {a, d, rest}) - mlp->forward(at::cat({a, d, rest}, -1)))
                .abs()
                .max()
                .item<double>(),
            1e-5);
}

// The k nearest other points, nearest first, as a brute-force sort of all distances gives
// them (random points: no ties), in every batch row.
TEST(PoseTransferNet, NearestNeighboursMatchBruteForce) {
  torch::manual_seed(4);
  const at::Tensor points = at::rand({3, 300, 3});
  const at::Tensor found = NearestNeighbours(points, 8);
  ASSERT_EQ(found.sizes(), (std::vector<int64_t>{3, 300, 8}));
  const at::Tensor expected =
      std::get<1>(at::cdist(points.to(at::kDouble), points.to(at::kDouble)).sort(-1)).narrow(-1, 1, 8);
  EXPECT_TRUE(found.equal(expected));
}

// A turn about +Y keeps each point's nearest others, so the facing ensemble finds them
// once for all its turns: given the unturned points' neighbours, the facing network scores
// turned points as it does finding their own.
TEST(PoseTransferNet, FacingLogitsTakeNeighboursFoundBeforeATurn) {
  PoseTransferNetOptions options{16, 32, 32};
  options.facing_points = 64;
  PoseTransferNet net(Humanoid24Tree(), options);
  net->eval();
  torch::NoGradGuard no_grad;
  torch::manual_seed(5);
  const at::Tensor points = at::rand({2, 64, 3}) - 0.5;
  const double angle = 2.0;
  const at::Tensor turn =
      at::tensor({static_cast<float>(std::cos(angle)), static_cast<float>(std::sin(angle))}).view({1, 2});
  const at::Tensor turned = at::matmul(points, YawRotation(turn).transpose(-1, -2));
  const at::Tensor before = NearestNeighbours(points, options.facing_neighbours);
  EXPECT_TRUE(NearestNeighbours(turned, options.facing_neighbours).equal(before));
  EXPECT_LT((net->FacingLogits(turned, before) - net->FacingLogits(turned)).abs().max().item<double>(),
            1e-5);
  // Not a no-op: the unturned points score differently.
  EXPECT_GT((net->FacingLogits(points) - net->FacingLogits(turned)).abs().max().item<double>(), 1e-4);
}

// The shared encoder's global feature pools kPooledPoints evenly spaced points of a larger
// mesh (as many as a training mesh has): the same feature as those points alone give,
// while every point keeps its own per-point features.
TEST(PoseTransferNet, GlobalFeaturePoolsEvenlySpacedPoints) {
  PoseTransferNet net(Humanoid24Tree(), PoseTransferNetOptions{16, 32, 32});
  net->eval();
  torch::NoGradGuard no_grad;
  torch::manual_seed(6);
  const at::Tensor points = at::rand({1, 3 * kPooledPoints + 5, 3}) - 0.5;
  const at::Tensor facing = at::tensor({1.0f, 0.0f}).view({1, 2});
  const MeshAnalysis all = net->Analyze(points, facing);
  const MeshAnalysis pooled = net->Analyze(EvenlySpaced(points, kPooledPoints), facing);
  EXPECT_EQ(all.local.size(1), points.size(1));
  EXPECT_LT((all.global - pooled.global).abs().max().item<double>(), 1e-6);
}

// The facing estimate of a large point set averages its interleaved subsets: with four
// subsets' worth of points it is the mean of the four subsets' own estimates.
TEST(PoseTransferNet, FacingEstimateAveragesInterleavedSubsets) {
  PoseTransferNetOptions options{16, 32, 32};
  options.facing_points = 32;
  PoseTransferNet net(Humanoid24Tree(), options);
  net->eval();
  torch::NoGradGuard no_grad;
  const std::vector<int64_t> turns = {0, kFacingTurns / 2};
  const at::Tensor points = at::rand({2, 4 * 32 + 3, 3}) - 0.5;
  at::Tensor mean = at::zeros({2, kFacingBins});
  for (int64_t o = 0; o < 4; ++o) {
    mean += net->FacingLogProbsOverTurns(points.slice(1, o, points.size(1), 4).narrow(1, 0, 32), turns) / 4;
  }
  EXPECT_LT((net->FacingLogProbsOverTurns(points, turns) - mean).abs().max().item<double>(), 1e-4);
  // Too few points for two subsets: one, spread over all of them.
  const at::Tensor few = points.narrow(1, 0, 40);
  EXPECT_LT((net->FacingLogProbsOverTurns(few, turns) -
             net->FacingLogProbsOverTurns(EvenlySpaced(few, 32), turns))
                .abs()
                .max()
                .item<double>(),
            1e-5);
}

TEST(PoseTransferNet, FacingIsAmbiguousWhenFrontAndBackCompete) {
  auto log_p = [](std::vector<double> p) {
    return at::tensor(p, at::kDouble).view({1, kFacingBins}).clamp_min(1e-12).log();
  };
  std::vector<double> sure(kFacingBins, 0.001), split = sure, flat(kFacingBins, 1.0 / kFacingBins);
  sure[3] = 0.7, sure[4] = 0.2, sure[11] = 0.02;  // 2.3% of the best's mass opposite it
  split[3] = 0.6, split[11] = 0.3;                 // front and back
  std::vector<double> shoulder = sure;
  shoulder[3] = 0.4, shoulder[7] = 0.45;  // a right angle apart: not a front/back confusion
  const at::Tensor ambiguous =
      FacingIsAmbiguous(at::cat({log_p(sure), log_p(split), log_p(flat), log_p(shoulder)}));
  EXPECT_EQ(ambiguous.sizes(), (at::IntArrayRef{4}));
  EXPECT_FALSE(ambiguous[0].item<bool>());
  EXPECT_TRUE(ambiguous[1].item<bool>());
  EXPECT_TRUE(ambiguous[2].item<bool>());   // under kFacingMinConfidence
  EXPECT_TRUE(ambiguous[3].item<bool>());   // the best bin's window holds only 0.45
}

// Meshes whose two-turn estimate is clear keep it; the ambiguous ones get the mean over
// all kFacingTurns turns. The shipped humanoid is sure of the sample character's facing
// and not of a sphere's.
TEST(PoseTransferNet, FacingEnsembleTakesAllTurnsOnlyForAmbiguousMeshes) {
  PT_ASSERT_OK_AND_ASSIGN(const LoadedModel model,
                          LoadModelVersion(POSETRANSFER_SOURCE_DIR "/models/humanoid/1"));
  PoseTransferNet net = model.net;
  net->eval();
  torch::NoGradGuard no_grad;
  PT_ASSERT_OK_AND_ASSIGN(const AttributedMesh character,
                          ReadMeshFile(POSETRANSFER_SOURCE_DIR "/samples/humanoid_src.obj"));
  const Mesh sphere = testing::Icosphere(3);
  std::vector<at::Tensor> samples;
  for (const Mesh* mesh : {&character.mesh, &sphere}) {
    PT_ASSERT_OK_AND_ASSIGN(const CanonicalFrame frame, FitCanonicalFrame(mesh->V, UpAxis::kPlusY));
    samples.push_back(CanonicalInputs(net, *mesh, frame).samples);
  }
  const at::Tensor points = at::cat(samples, 0);  // (2, 1024, 3)
  std::vector<int64_t> every(kFacingTurns);
  std::iota(every.begin(), every.end(), 0);
  const at::Tensor two = net->FacingLogProbsOverTurns(points, {0, kFacingTurns / 2});
  const at::Tensor all = net->FacingLogProbsOverTurns(points, every);
  const at::Tensor ambiguous = FacingIsAmbiguous(two);
  EXPECT_FALSE(ambiguous[0].item<bool>());
  EXPECT_TRUE(ambiguous[1].item<bool>());
  const at::Tensor expected = at::where(ambiguous.unsqueeze(1), all, two);
  EXPECT_LT((net->FacingLogitsOverTurns(points) - expected).abs().max().item<double>(), 1e-5);
  // One mesh at a time gives the same.
  EXPECT_LT((net->FacingLogitsOverTurns(points.narrow(0, 1, 1)) - all.narrow(0, 1, 1))
                .abs()
                .max()
                .item<double>(),
            1e-5);
}

// A given facing is used as is outside training: nothing is estimated, and the keypoints
// are those of the estimate's path fed the same facing. Training still estimates.
TEST(PoseTransferNet, GivenFacingSkipsTheEstimateOutsideTraining) {
  PoseTransferNetOptions options{16, 32, 32};
  options.facing_points = 32;
  PoseTransferNet net(Humanoid24Tree(), options);
  torch::NoGradGuard no_grad;
  const at::Tensor points = at::rand({2, 200, 3}) - 0.5;
  const at::Tensor facing = at::tensor({0.6f, 0.8f, -1.0f, 0.0f}).view({2, 2});
  net->eval();
  const MeshAnalysis given = net->Analyze(points, facing);
  EXPECT_FALSE(given.facing_logits.defined());
  EXPECT_TRUE(given.facing.equal(facing));
  net->train();
  const MeshAnalysis trained = net->Analyze(points, facing);
  ASSERT_TRUE(trained.facing_logits.defined());
  EXPECT_EQ(trained.facing_logits.size(1), kFacingBins);
  // The detector reads the same turned points either way.
  EXPECT_LT((trained.keypoints - given.keypoints).abs().max().item<double>(), 1e-5);
}

// The benchmark's facing of labelled joints (LabelledForward, Eigen) is the one the
// networks are trained to (FacingFromJoints, LibTorch), for both trees.
TEST(PoseTransferNet, FacingFromJointsIsTheBenchmarksLabelledForward) {
  at::manual_seed(5);
  for (const KinematicTree* tree : {&Humanoid24Tree(), &Quadruped26Tree()}) {
    for (int trial = 0; trial < 8; ++trial) {
      const at::Tensor joints = at::rand({1, tree->num_joints(), 3}, at::kDouble) - 0.5;
      Keypoints labels(tree->num_joints(), 3);
      for (int k = 0; k < tree->num_joints(); ++k) {
        for (int c = 0; c < 3; ++c) labels(k, c) = joints[0][k][c].item<double>();
      }
      const at::Tensor cos_sin = FacingFromJoints(*tree, joints)[0];
      // yaw with R_y (0, 0, 1) = (sin, 0, cos).
      const Eigen::Vector3d from_net(cos_sin[1].item<double>(), 0, cos_sin[0].item<double>());
      EXPECT_TRUE(LabelledForward(*tree, labels).isApprox(from_net, 1e-9)) << tree->name();
    }
  }
}

TEST(PoseTransferNet, MirrorJointsSwapLeftAndRight) {
  const KinematicTree& humanoid = Humanoid24Tree();
  const std::vector<int64_t> mirror = MirrorJoints(humanoid);
  ASSERT_EQ(mirror.size(), static_cast<size_t>(humanoid.num_joints()));
  EXPECT_EQ(mirror[*humanoid.JointIndex("left_hip")], *humanoid.JointIndex("right_hip"));
  EXPECT_EQ(mirror[*humanoid.JointIndex("right_hand")], *humanoid.JointIndex("left_hand"));
  EXPECT_EQ(mirror[*humanoid.JointIndex("pelvis")], *humanoid.JointIndex("pelvis"));
  for (int j = 0; j < humanoid.num_joints(); ++j) EXPECT_EQ(mirror[mirror[j]], j);
  const KinematicTree& quadruped = Quadruped26Tree();
  EXPECT_EQ(MirrorJoints(quadruped)[*quadruped.JointIndex("back_left_paw")],
            *quadruped.JointIndex("back_right_paw"));
  // A left without a right: no mirror.
  const absl::StatusOr<KinematicTree> lopsided =
      KinematicTree::Create("lopsided", {"root", "left_arm"}, {KinematicTree::kNone, 0},
                            {1, KinematicTree::kNone});
  ASSERT_TRUE(lopsided.ok()) << lopsided.status();
  EXPECT_TRUE(MirrorJoints(*lopsided).empty());
}

// With mirror_keypoints, outside training the detector's keypoints (both stages) are the
// mean of what it detects on the points and on their mirror image across the plane it
// faces along (left and right swapped back), each as training detects it with the same
// given facing. So the mirror image of a mesh gets the mirror image of its keypoints.
TEST(PoseTransferNet, DetectorAveragesItsMirrorImageOutsideTraining) {
  PoseTransferNetOptions options{16, 32, 32};
  options.facing_points = 32;
  options.keypoint_refinement = true;
  PoseTransferNet net(Humanoid24Tree(), options);
  net->set_mirror_keypoints(true);
  torch::NoGradGuard no_grad;
  {  // Give the second stage a correction of its own.
    auto last = net->named_modules()["keypoint_refine_head"]->as<torch::nn::Sequential>();
    at::manual_seed(5);
    last->ptr<torch::nn::LinearImpl>(last->size() - 1)->weight.normal_(0.0, 0.05);
  }
  const at::Tensor points = at::rand({1, 200, 3}) - 0.5;
  const at::Tensor facing = at::tensor({0.6f, 0.8f}).view({1, 2});
  // The reflection x -> -x of the frame facing +Z, in the input's frame: R F R^T.
  const at::Tensor R = YawRotation(facing)[0];
  const at::Tensor reflect = at::matmul(R * at::tensor({-1.0f, 1.0f, 1.0f}).view({1, 3}), R.t());
  const at::Tensor mirrored = at::matmul(points, reflect);
  const std::vector<int64_t> partners = MirrorJoints(net->tree());
  const at::Tensor partner = at::tensor(partners);
  auto unmirror = [&](const at::Tensor& k) {
    return at::matmul(k, reflect).index_select(1, partner);
  };
  auto largest = [](const at::Tensor& t) { return t.abs().max().item<double>(); };

  net->train();
  const MeshAnalysis a = net->Analyze(points, facing);
  const MeshAnalysis b = net->Analyze(mirrored, facing);
  net->eval();
  const MeshAnalysis both = net->Analyze(points, facing);
  const MeshAnalysis both_mirrored = net->Analyze(mirrored, facing);
  EXPECT_GT(largest(a.keypoints - unmirror(b.keypoints)), 1e-3);
  EXPECT_LT(largest(both.keypoints - (a.keypoints + unmirror(b.keypoints)) * 0.5), 1e-5);
  EXPECT_LT(largest(both.coarse_keypoints - (a.coarse_keypoints + unmirror(b.coarse_keypoints)) * 0.5),
            1e-5);
  EXPECT_GT(largest(both.keypoints - both.coarse_keypoints), 1e-4);
  EXPECT_LT(largest(both.keypoints - unmirror(both_mirrored.keypoints)), 1e-5);
  // Off (the default), eval detects as training does.
  net->set_mirror_keypoints(false);
  EXPECT_LT(largest(net->Analyze(points, facing).keypoints - a.keypoints), 1e-5);
}

// A small humanoid network with a two-stage detector, its weights drawn after
// at::manual_seed(seed), in eval mode.
PoseTransferNet SmallTwoStageNet(uint64_t seed) {
  at::manual_seed(seed);
  PoseTransferNetOptions options{16, 32, 32};
  options.keypoint_refinement = true;
  PoseTransferNet net(Humanoid24Tree(), options);
  net->eval();
  return net;
}

// With keypoint readings, outside training, the detector reads each set of samples held
// one after the other and averages its answers; the facing is the first set's; one
// reading (the default) and training read the samples as one set.
TEST(PoseTransferNet, DetectorAveragesItsReadingsOutsideTraining) {
  PoseTransferNet net = SmallTwoStageNet(4);
  torch::NoGradGuard no_grad;
  const at::Tensor points = at::rand({1, 300, 3}) - 0.5;
  const at::Tensor first = at::rand({1, 120, 3}) - 0.5, second = at::rand({1, 120, 3}) - 0.5;
  const at::Tensor both = at::cat({first, second}, 1);
  auto largest = [](const at::Tensor& t) { return t.abs().max().item<double>(); };
  const at::Tensor facing = at::tensor({0.6f, 0.8f}).view({1, 2});
  const MeshAnalysis a = net->Analyze(points, facing, true, first);
  const MeshAnalysis b = net->Analyze(points, facing, true, second);
  const MeshAnalysis one_set = net->Analyze(points, facing, true, both);
  net->set_keypoint_readings(2);
  const MeshAnalysis two = net->Analyze(points, facing, true, both);
  EXPECT_GT(largest(a.keypoints - b.keypoints), 1e-3);
  EXPECT_GT(largest(one_set.keypoints - two.keypoints), 1e-4);
  EXPECT_LT(largest(two.keypoints - (a.keypoints + b.keypoints) * 0.5), 1e-5);
  EXPECT_LT(largest(two.coarse_keypoints - (a.coarse_keypoints + b.coarse_keypoints) * 0.5), 1e-5);
  // An estimated facing reads the first set only.
  const at::Tensor facing_of_two = net->Analyze(points, {}, true, both).facing;
  net->set_keypoint_readings(1);
  const at::Tensor facing_of_first = net->Analyze(points, {}, true, first).facing;
  EXPECT_LT(largest(facing_of_two - facing_of_first), 1e-6);
  // Training reads the samples as one set.
  net->train();
  const at::Tensor trained_one = net->Analyze(points, facing, true, both).keypoints;
  net->set_keypoint_readings(2);
  const at::Tensor trained_two = net->Analyze(points, facing, true, both).keypoints;
  EXPECT_LT(largest(trained_one - trained_two), 1e-5);
}

// With keypoint subsets, outside training, the detector reads the even and the odd points
// of a set each on its own and averages the answers, and the twist reads the mean of
// their global features; the facing still reads the whole set; training reads the whole.
TEST(PoseTransferNet, DetectorAveragesInterleavedSubsetsOutsideTraining) {
  PoseTransferNet net = SmallTwoStageNet(6);
  torch::NoGradGuard no_grad;
  const at::Tensor points = at::rand({1, 300, 3}) - 0.5;
  const at::Tensor samples = at::rand({1, 240, 3}) - 0.5;
  const at::Tensor even = samples.index_select(1, at::arange(0, 240, 2, at::kLong));
  const at::Tensor odd = samples.index_select(1, at::arange(1, 240, 2, at::kLong));
  auto largest = [](const at::Tensor& t) { return t.abs().max().item<double>(); };
  const at::Tensor facing = at::tensor({0.6f, 0.8f}).view({1, 2});
  const MeshAnalysis whole = net->Analyze(points, facing, true, samples);
  const MeshAnalysis a = net->Analyze(points, facing, true, even);
  const MeshAnalysis b = net->Analyze(points, facing, true, odd);
  const at::Tensor whole_facing = net->Analyze(points, {}, true, samples).facing;
  net->set_keypoint_subsets(2);
  const MeshAnalysis halves = net->Analyze(points, facing, true, samples);
  EXPECT_GT(largest(whole.keypoints - halves.keypoints), 1e-4);
  EXPECT_LT(largest(halves.keypoints - (a.keypoints + b.keypoints) * 0.5), 1e-5);
  EXPECT_LT(largest(halves.coarse_keypoints - (a.coarse_keypoints + b.coarse_keypoints) * 0.5),
            1e-5);
  EXPECT_GT(largest(a.twist_global - b.twist_global), 1e-4);
  EXPECT_LT(largest(halves.twist_global - (a.twist_global + b.twist_global) * 0.5), 1e-6);
  EXPECT_LT(largest(net->Analyze(points, {}, true, samples).facing - whole_facing), 1e-6);
  // Halves of 30 points would have fewer than the detector's 16 neighbours: read whole.
  const at::Tensor few = samples.narrow(1, 0, 30);
  const at::Tensor few_halves = net->Analyze(points, facing, true, few).keypoints;
  net->set_keypoint_subsets(1);
  EXPECT_LT(largest(few_halves - net->Analyze(points, facing, true, few).keypoints), 1e-6);
  net->set_keypoint_subsets(2);
  net->train();
  const at::Tensor trained = net->Analyze(points, facing, true, samples).keypoints;
  net->set_keypoint_subsets(1);
  EXPECT_LT(largest(trained - net->Analyze(points, facing, true, samples).keypoints), 1e-5);
}

TEST(Losses, CenteredErrorIgnoresTranslationOnly) {
  // The self and cycle terms compare shapes up to translation (the root may move).
  const at::Tensor a = at::randn({2, 50, 3});
  EXPECT_NEAR(CenteredSquaredError(a + 3.0, a).max().item<float>(), 0.0f, 1e-10f);
  EXPECT_GT(CenteredSquaredError(a * 1.1, a).min().item<float>(), 1e-4f);
}

// A perfect model (true keypoints, twists and weights: the oracle) makes the cycle and
// self terms vanish: F(A, B) reproduces B, and F(D, F(A, C)) reproduces C, for rest-pose
// A and D (posed ones add the LBS floor the oracle tests measure).
TEST(Losses, CycleAndSelfTermsVanishForAPerfectModel) {
  const KinematicTree& tree = Humanoid24Tree();
  const synth::Character a = synth::BuildCharacter(tree, "a", 21);
  const synth::Character b = synth::BuildCharacter(tree, "b", 22);
  std::mt19937_64 rng(23);
  const synth::Pose rest = synth::RestPose(tree), pose_b = synth::SamplePose(tree, rng),
                    pose_c = synth::ClipPose(tree, "walk", 5, 30, 0.5, 1.0, 60.0);
  auto posed = [&](const synth::Character& c, const synth::Pose& p) {
    return synth::PoseRestMesh(tree, c.rest_joints, c.train.mesh.V, c.train.weights, p);
  };
  auto labels = [](const Keypoints& k, const synth::Pose& p) {
    MeshLabels l;
    l.keypoints = k;
    l.local_rotations = p.local;
    return l;
  };
  const synth::PosedMesh A = posed(a, rest), B = posed(a, pose_b), C = posed(b, pose_c),
                         D = posed(b, rest);
  auto term = [](const Vertices& x, const Vertices& y) {
    return CenteredSquaredError(MatrixToTensor(x).unsqueeze(0), MatrixToTensor(y).unsqueeze(0))
        .item<double>();
  };
  const OracleResult self = OracleTransfer(tree, A.V, a.train.weights, labels(A.joints, rest),
                                           labels(B.joints, pose_b), true);
  const OracleResult main = OracleTransfer(tree, A.V, a.train.weights, labels(A.joints, rest),
                                           labels(C.joints, pose_c), true);
  const OracleResult cycle = OracleTransfer(tree, D.V, b.train.weights, labels(D.joints, rest),
                                            labels(main.keypoints, pose_c), true);
  EXPECT_LT(term(self.V, B.V), 1e-12);
  EXPECT_LT(term(cycle.V, C.V), 1e-12);
  // Sanity: the terms do measure pose differences.
  EXPECT_GT(term(D.V, C.V), 1e-4);
  EXPECT_GT(term(A.V, B.V), 1e-4);
}

TEST(ModelRepository, PublishLoadAndRefuseDamage) {
  const std::string root = TempDir("repo");
  PoseTransferNet net(Quadruped26Tree(), PoseTransferNetOptions{16, 32, 32});
  PT_ASSERT_OK_AND_ASSIGN(const PublishedModel v1,
                          PublishModelVersion(root, "quadruped", net, "{}", "{\"x\": 1}"));
  PT_ASSERT_OK_AND_ASSIGN(const PublishedModel v2,
                          PublishModelVersion(root, "quadruped", net, "{}", "{}"));
  EXPECT_EQ(v1.version, 1);
  EXPECT_EQ(v2.version, 2);
  PT_ASSERT_OK_AND_ASSIGN(LoadedModel loaded, LoadModelVersion(v1.directory));
  EXPECT_EQ(loaded.tree, "quadruped-26");
  const at::Tensor x = at::randn({1, 40, 3});
  torch::NoGradGuard no_grad;
  net->eval();
  EXPECT_TRUE(at::allclose(net->Analyze(x).keypoints, loaded.net->Analyze(x).keypoints));
  // No temporary folders are left behind.
  for (const auto& e : std::filesystem::directory_iterator(root + "/quadruped")) {
    EXPECT_NE(e.path().filename().string().rfind(".tmp", 0), 0u) << e.path();
  }
  {  // a flipped byte in the weights
    std::fstream f(v2.directory + "/model.pt", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(100);
    f.put('\x7f');
  }
  EXPECT_THAT(LoadModelVersion(v2.directory), StatusIs(absl::StatusCode::kDataLoss));
  std::filesystem::remove(v1.directory + "/manifest.json");  // half-written version
  EXPECT_THAT(LoadModelVersion(v1.directory), StatusIs(absl::StatusCode::kNotFound));
  {  // non-finite weights with a valid checksum
    PoseTransferNet bad(Quadruped26Tree(), PoseTransferNetOptions{16, 32, 32});
    bad->parameters()[0].data().fill_(std::nanf(""));
    PT_ASSERT_OK_AND_ASSIGN(const PublishedModel v3,
                            PublishModelVersion(root, "quadruped", bad, "{}", "{}"));
    EXPECT_THAT(LoadModelVersion(v3.directory), StatusIs(absl::StatusCode::kInvalidArgument));
  }
  std::filesystem::remove_all(root);
}

// The facing network's point and neighbour counts, the surface samples and the keypoint
// refinement travel in the manifest; a manifest without them (versions made before they
// were options) loads with 256, 8, the vertices and one detector stage.
TEST(ModelRepository, NetworkSettingsTravelInTheManifest) {
  const std::string root = TempDir("facing");
  PoseTransferNetOptions options{16, 32, 32};
  options.facing_points = 64;
  options.facing_neighbours = 4;
  options.surface_samples = 512;
  options.keypoint_refinement = true;
  options.keypoint_context_layers = 2;
  options.facing_check = true;
  PoseTransferNet net(Humanoid24Tree(), options);
  PT_ASSERT_OK_AND_ASSIGN(const PublishedModel v1, PublishModelVersion(root, "h", net, "{}", "{}"));
  PT_ASSERT_OK_AND_ASSIGN(LoadedModel loaded, LoadModelVersion(v1.directory));
  EXPECT_EQ(loaded.net->options().facing_points, 64);
  EXPECT_EQ(loaded.net->options().facing_neighbours, 4);
  EXPECT_EQ(loaded.net->options().surface_samples, 512);
  EXPECT_TRUE(loaded.net->options().keypoint_refinement);
  EXPECT_EQ(loaded.net->options().keypoint_context_layers, 2);
  EXPECT_TRUE(loaded.net->options().facing_check);
  const std::string manifest_path = v1.directory + "/manifest.json";
  PT_ASSERT_OK_AND_ASSIGN(const std::string text, ReadFileBytes(manifest_path, 1 << 20));
  nlohmann::json manifest = nlohmann::json::parse(text);
  manifest["network"].erase("facing_points");
  manifest["network"].erase("facing_neighbours");
  manifest["network"].erase("surface_samples");
  manifest["network"].erase("keypoint_refinement");
  manifest["network"].erase("keypoint_context_layers");
  manifest["network"].erase("facing_check");
  ASSERT_TRUE(WriteFileAtomically(manifest_path, manifest.dump()).ok());
  PT_ASSERT_OK_AND_ASSIGN(LoadedModel old, LoadModelVersion(v1.directory));
  EXPECT_EQ(old.net->options().facing_points, 256);
  EXPECT_EQ(old.net->options().facing_neighbours, 8);
  EXPECT_EQ(old.net->options().surface_samples, 0);  // older models read the vertices
  EXPECT_FALSE(old.net->options().keypoint_refinement);
  EXPECT_EQ(old.net->options().keypoint_context_layers, 0);
  EXPECT_FALSE(old.net->options().facing_check);
  for (const auto& [key, bad] : {std::pair{"facing_points", 3}, {"surface_samples", 8},
                                 {"keypoint_context_layers", -1}}) {
    nlohmann::json damaged = manifest;
    damaged["network"][key] = bad;
    ASSERT_TRUE(WriteFileAtomically(manifest_path, damaged.dump()).ok());
    EXPECT_THAT(LoadModelVersion(v1.directory), StatusIs(absl::StatusCode::kInvalidArgument))
        << key;
  }
  std::filesystem::remove_all(root);
}

// An untrained small model, published and loaded, and two characters to transfer between.
class PoseTransferRunnerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    PoseTransferNet net(Humanoid24Tree(), PoseTransferNetOptions{16, 32, 32});
    PT_ASSERT_OK_AND_ASSIGN(const PublishedModel v,
                            PublishModelVersion(root, "h", net, "{}", "{}"));
    model_dir = v.directory;
    PT_ASSERT_OK_AND_ASSIGN(runner, PoseTransferRunner::Load(model_dir, {.threads = 1}));
  }
  void TearDown() override { std::filesystem::remove_all(root); }

  const std::string root = TempDir("runner");
  std::string model_dir;
  std::unique_ptr<PoseTransferRunner> runner;
  const synth::Character a = synth::BuildCharacter(Humanoid24Tree(), "a", 1);
  const synth::Character b = synth::BuildCharacter(Humanoid24Tree(), "b", 2);
};

TEST_F(PoseTransferRunnerTest, TransfersAnyVertexCountAndRefusesBadMeshes) {
  PT_ASSERT_OK_AND_ASSIGN(const RunnerResult r,
                          runner->Transfer(a.train.mesh, b.test.mesh, {}));
  EXPECT_EQ(r.V.rows(), a.train.mesh.num_vertices());
  EXPECT_TRUE(r.V.allFinite());
  EXPECT_EQ(r.weights.rows(), a.train.mesh.num_vertices());
  EXPECT_LT((r.weights.rowwise().sum().array() - 1).abs().maxCoeff(), 1e-4f);
  EXPECT_EQ(r.local_rotations.size(), 24u);
  Mesh nan = a.train.mesh;
  nan.V(0, 0) = std::nanf("");
  EXPECT_THAT(runner->Transfer(nan, b.test.mesh, {}),
              StatusIs(absl::StatusCode::kInvalidArgument));
}

// Clients send characters in their own units, places and up axes. A source in units of
// 1/64 m (about centimetres) and a target in units of 1024 m, both +Z up, transfer exactly
// as the plain meshes do, in the source's own frame (its keypoints too, the target's in
// its own): powers of two scale floats without rounding, so nothing may differ but for
// float rounding in the networks. Moved far from the origin, the inputs themselves round
// (a vertex's low bits go), which can move a few of the surface samples the networks read
// from one triangle to another level with it: the result stays within 2% of the body's
// size of the plain one.
TEST_F(PoseTransferRunnerTest, TransferIgnoresEachMeshsUnitPlaceAndUpAxis) {
  PT_ASSERT_OK_AND_ASSIGN(const RunnerResult plain,
                          runner->Transfer(a.train.mesh, b.test.mesh, {}));
  // +Y up -> +Z up: (x, y, z) -> (x, -z, y), the inverse of the canonical frame's turn;
  // then scaled and moved. (N, 3) in, (N, 3) doubles out.
  auto moved = [](const auto& V, double scale, const Eigen::RowVector3d& offset) {
    const Eigen::MatrixX3d d = V.template cast<double>();
    Eigen::MatrixX3d out(d.rows(), 3);
    out << d.col(0), -d.col(2), d.col(1);
    return Eigen::MatrixX3d((out * scale).rowwise() + offset);
  };
  const double extent =
      (a.train.mesh.V.colwise().maxCoeff() - a.train.mesh.V.colwise().minCoeff()).maxCoeff();
  // The largest difference relative to the mesh's size in its own units.
  auto relative = [&](const Eigen::MatrixX3d& got, const Eigen::MatrixX3d& want, double scale) {
    return (got - want).cwiseAbs().maxCoeff() / (scale * extent);
  };
  const MeshOrientation z_up{UpAxis::kPlusZ, std::nullopt};
  for (const auto& [offset, tolerance] :
       {std::pair{Eigen::RowVector3d(0, 0, 0), 1e-5}, {Eigen::RowVector3d(3, -1, 0.5), 0.02}}) {
    const double source_scale = 64, target_scale = 1.0 / 1024;
    const Eigen::RowVector3d source_offset = offset * source_scale,
                             target_offset = offset * target_scale;
    Mesh source = a.train.mesh, target = b.test.mesh;
    source.V = moved(a.train.mesh.V, source_scale, source_offset).cast<float>();
    target.V = moved(b.test.mesh.V, target_scale, target_offset).cast<float>();
    PT_ASSERT_OK_AND_ASSIGN(const AnalysisResult s, runner->Analyze(source, z_up));
    PT_ASSERT_OK_AND_ASSIGN(const AnalysisResult t,
                            runner->Analyze(target, z_up, AnalysisRole::kTarget));
    PT_ASSERT_OK_AND_ASSIGN(const RunnerResult r, runner->Transfer(*s.analysis, *t.analysis, {}));
    EXPECT_LT(relative(r.V.cast<double>(), moved(plain.V, source_scale, source_offset),
                       source_scale),
              tolerance);
    EXPECT_LT((r.weights - plain.weights).cwiseAbs().maxCoeff(), tolerance < 1e-3 ? 1e-4 : 0.05);
    EXPECT_LT(relative(r.source_keypoints,
                       moved(plain.source_keypoints, source_scale, source_offset), source_scale),
              tolerance);
    EXPECT_LT(relative(r.target_keypoints,
                       moved(plain.target_keypoints, target_scale, target_offset), target_scale),
              tolerance);
  }
}

// A target needs no skinning: its cheaper analysis gives the same keypoints (up to float
// rounding: its joint placement encodes only the pooled points) and the same transfer, and
// cannot stand in for a source.
TEST_F(PoseTransferRunnerTest, TargetAnalysisSkipsTheWeightsButNotTheResult) {
  PT_ASSERT_OK_AND_ASSIGN(const AnalysisResult s, runner->Analyze(a.train.mesh, {}));
  PT_ASSERT_OK_AND_ASSIGN(const AnalysisResult full, runner->Analyze(b.test.mesh, {}));
  PT_ASSERT_OK_AND_ASSIGN(const AnalysisResult t,
                          runner->Analyze(b.test.mesh, {}, AnalysisRole::kTarget));
  EXPECT_EQ(full.weights.rows(), b.test.mesh.num_vertices());
  EXPECT_EQ(t.weights.size(), 0);
  EXPECT_TRUE(t.keypoints.isApprox(full.keypoints, 1e-6));
  PT_ASSERT_OK_AND_ASSIGN(const RunnerResult via_full,
                          runner->Transfer(*s.analysis, *full.analysis, {}));
  PT_ASSERT_OK_AND_ASSIGN(const RunnerResult via_target,
                          runner->Transfer(*s.analysis, *t.analysis, {}));
  PT_ASSERT_OK_AND_ASSIGN(const RunnerResult two_meshes,
                          runner->Transfer(a.train.mesh, b.test.mesh, {}));
  EXPECT_TRUE(via_target.V.isApprox(via_full.V));
  EXPECT_TRUE(two_meshes.V.isApprox(via_full.V));
  EXPECT_THAT(runner->Transfer(*t.analysis, *s.analysis, {}),
              StatusIs(absl::StatusCode::kFailedPrecondition));
}

// A transfer may ask for the surface fit: the target keypoints it reports are the fitted
// ones, the result changes, and steps out of range (below -1, the default) are refused
// before any work. The overlay check is off: an untrained model's facing is a coin toss,
// and where the check turns the target, the keypoints reported are those of its turned
// reading, not t's.
TEST_F(PoseTransferRunnerTest, SurfaceFitMovesTheTargetKeypoints) {
  PT_ASSERT_OK_AND_ASSIGN(
      runner, PoseTransferRunner::Load(model_dir, {.threads = 1, .facing_overlay_check = false}));
  PT_ASSERT_OK_AND_ASSIGN(const AnalysisResult s, runner->Analyze(a.train.mesh, {}));
  PT_ASSERT_OK_AND_ASSIGN(const AnalysisResult t,
                          runner->Analyze(b.test.mesh, {}, AnalysisRole::kTarget));
  PT_ASSERT_OK_AND_ASSIGN(const RunnerResult plain,
                          runner->Transfer(*s.analysis, *t.analysis, {.fit_steps = 0}));
  PT_ASSERT_OK_AND_ASSIGN(const RunnerResult fitted,
                          runner->Transfer(*s.analysis, *t.analysis, {.fit_steps = 5}));
  EXPECT_TRUE(plain.target_keypoints.isApprox(t.keypoints));
  EXPECT_GT((fitted.target_keypoints - t.keypoints).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_GT((fitted.V - plain.V).cwiseAbs().maxCoeff(), 1e-5f);
  EXPECT_TRUE(fitted.V.allFinite());
  for (int steps : {-2, kMaxSurfaceFitSteps + 1}) {
    EXPECT_THAT(runner->Transfer(*s.analysis, *t.analysis, {.fit_steps = steps}),
                StatusIs(absl::StatusCode::kInvalidArgument, ::testing::HasSubstr("steps")));
  }
}

// A transfer that does not say how many steps (-1) makes the runner's default fit: the
// same as asking for kDefaultSurfaceFitSteps, unless the runner was loaded with another
// default (RunnerOptions::fit_steps; 0: none). Defaults out of range are refused.
TEST_F(PoseTransferRunnerTest, TransferWithoutStepsMakesTheRunnersDefaultFit) {
  const auto transfer = [&](const PoseTransferRunner& r, int steps) {
    absl::StatusOr<AnalysisResult> s = r.Analyze(a.train.mesh, {});
    absl::StatusOr<AnalysisResult> t = r.Analyze(b.test.mesh, {}, AnalysisRole::kTarget);
    EXPECT_TRUE(s.ok() && t.ok());
    return r.Transfer(*s->analysis, *t->analysis, {.fit_steps = steps});
  };
  PT_ASSERT_OK_AND_ASSIGN(const RunnerResult by_default, transfer(*runner, -1));
  PT_ASSERT_OK_AND_ASSIGN(const RunnerResult one, transfer(*runner, kDefaultSurfaceFitSteps));
  PT_ASSERT_OK_AND_ASSIGN(const RunnerResult none, transfer(*runner, 0));
  EXPECT_TRUE(by_default.target_keypoints.isApprox(one.target_keypoints, 1e-12));
  EXPECT_TRUE(by_default.V.isApprox(one.V, 1e-6f));
  EXPECT_GT((by_default.target_keypoints - none.target_keypoints).cwiseAbs().maxCoeff(), 1e-5);
  for (int steps : {0, 3}) {
    PT_ASSERT_OK_AND_ASSIGN(
        const std::unique_ptr<PoseTransferRunner> other,
        PoseTransferRunner::Load(model_dir, {.threads = 1, .fit_steps = steps}));
    PT_ASSERT_OK_AND_ASSIGN(const RunnerResult other_default, transfer(*other, -1));
    PT_ASSERT_OK_AND_ASSIGN(const RunnerResult asked, transfer(*runner, steps));
    EXPECT_TRUE(other_default.target_keypoints.isApprox(asked.target_keypoints, 1e-12))
        << steps;
  }
  for (int steps : {-2, kMaxSurfaceFitSteps + 1}) {
    EXPECT_THAT(PoseTransferRunner::Load(model_dir, {.fit_steps = steps}),
                StatusIs(absl::StatusCode::kInvalidArgument, ::testing::HasSubstr("fit_steps")));
  }
}

// The surface fit makes quadruped results worse, so a quadruped model refuses it and
// makes none by default.
TEST(PoseTransferRunner, QuadrupedModelRefusesTheSurfaceFit) {
  const std::string root = TempDir("quadruped_runner");
  PoseTransferNet net(Quadruped26Tree(), PoseTransferNetOptions{16, 32, 32});
  PT_ASSERT_OK_AND_ASSIGN(const PublishedModel v, PublishModelVersion(root, "q", net, "{}", "{}"));
  PT_ASSERT_OK_AND_ASSIGN(const std::unique_ptr<PoseTransferRunner> runner,
                          PoseTransferRunner::Load(v.directory, {.threads = 1}));
  const synth::Character q = synth::BuildCharacter(Quadruped26Tree(), "q", 3);
  // By default it makes no fit.
  PT_ASSERT_OK_AND_ASSIGN(const RunnerResult by_default,
                          runner->Transfer(q.train.mesh, q.train.mesh, {}));
  PT_ASSERT_OK_AND_ASSIGN(const RunnerResult none,
                          runner->Transfer(q.train.mesh, q.train.mesh, {.fit_steps = 0}));
  EXPECT_TRUE(by_default.target_keypoints.isApprox(none.target_keypoints, 1e-12));
  EXPECT_THAT(runner->Transfer(q.train.mesh, q.train.mesh, {.fit_steps = 5}),
              StatusIs(absl::StatusCode::kFailedPrecondition, ::testing::HasSubstr("humanoid")));
  std::filesystem::remove_all(root);
}

// The skeleton's twist references reach the IK of transfers outside training only, and a
// runner can turn them off: with them off the hips', shoulders' and chest's twist is the
// twist network's alone, and the result differs.
TEST(PoseTransferRunner, SkeletonTwistIsASettingOutsideTraining) {
  PoseTransferNet net(Humanoid24Tree(), PoseTransferNetOptions{16, 32, 32});
  net->eval();
  ASSERT_TRUE(net->twist_references().defined());
  EXPECT_TRUE(net->twist_references().equal(TwistReferences(Humanoid24Tree())));
  net->train();
  EXPECT_FALSE(net->twist_references().defined());
  net->eval();
  net->set_skeleton_twist(false);
  EXPECT_FALSE(net->twist_references().defined());
  net->set_skeleton_twist(true);

  const std::string root = TempDir("skeleton_twist");
  PT_ASSERT_OK_AND_ASSIGN(const PublishedModel v, PublishModelVersion(root, "h", net, "{}", "{}"));
  PT_ASSERT_OK_AND_ASSIGN(const std::unique_ptr<PoseTransferRunner> with,
                          PoseTransferRunner::Load(v.directory, {.threads = 1}));
  PT_ASSERT_OK_AND_ASSIGN(
      const std::unique_ptr<PoseTransferRunner> without,
      PoseTransferRunner::Load(v.directory, {.threads = 1, .skeleton_twist = false}));
  const synth::Character a = synth::BuildCharacter(Humanoid24Tree(), "a", 1);
  const synth::Character b = synth::BuildCharacter(Humanoid24Tree(), "b", 2);
  std::mt19937_64 rng(5);
  Mesh posed = b.train.mesh;
  posed.V = synth::PoseRestMesh(Humanoid24Tree(), b.rest_joints, b.train.mesh.V, b.train.weights,
                                synth::SamplePose(Humanoid24Tree(), rng))
                .V;
  PT_ASSERT_OK_AND_ASSIGN(const RunnerResult r1, with->Transfer(a.train.mesh, posed, {}));
  PT_ASSERT_OK_AND_ASSIGN(const RunnerResult r0, without->Transfer(a.train.mesh, posed, {}));
  EXPECT_GT((r1.V - r0.V).cwiseAbs().maxCoeff(), 1e-4f);
  std::filesystem::remove_all(root);
}

// Joints a client knows (its rig's) replace the detected ones: the analysis returns them,
// and a mesh transferred onto itself, both given the same joints, keeps them (identity
// rotations; the default surface fit leaves given keypoints alone). Anything but K finite
// rows is refused.
TEST_F(PoseTransferRunnerTest, GivenKeypointsReplaceTheDetectedOnes) {
  Keypoints joints = a.rest_joints;
  joints.col(0).array() += 0.01;
  PT_ASSERT_OK_AND_ASSIGN(const AnalysisResult detected, runner->Analyze(a.train.mesh, {}));
  PT_ASSERT_OK_AND_ASSIGN(const AnalysisResult s,
                          runner->Analyze(a.train.mesh, {}, AnalysisRole::kSource, &joints));
  PT_ASSERT_OK_AND_ASSIGN(const AnalysisResult t,
                          runner->Analyze(a.train.mesh, {}, AnalysisRole::kTarget, &joints));
  EXPECT_GT((detected.keypoints - joints).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_LT((s.keypoints - joints).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_LT((t.keypoints - joints).cwiseAbs().maxCoeff(), 1e-5);
  PT_ASSERT_OK_AND_ASSIGN(const RunnerResult r, runner->Transfer(*s.analysis, *t.analysis, {}));
  // The default surface fit leaves given target keypoints as they are.
  EXPECT_LT((r.target_keypoints - joints).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_LT((r.result_keypoints - joints).cwiseAbs().maxCoeff(), 1e-4);
  for (const Eigen::Matrix3d& L : r.local_rotations) {
    EXPECT_LT((L - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-4);
  }
  const Keypoints too_few = joints.topRows(3);
  EXPECT_THAT(runner->Analyze(a.train.mesh, {}, AnalysisRole::kSource, &too_few),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::HasSubstr("has 24 joints")));
  Keypoints nan = joints;
  nan(5, 1) = std::nan("");
  EXPECT_THAT(runner->Analyze(a.train.mesh, {}, AnalysisRole::kTarget, &nan),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::HasSubstr("NaN")));
}

// Skinning weights a client knows (its rig's) replace the skinning network's: the analysis
// and the transfer return them, each row renormalised. A target's weights, or weights that
// are not one row per vertex of K non-negative values summing to 1, are refused.
TEST_F(PoseTransferRunnerTest, GivenWeightsReplaceTheSkinningNetworks) {
  const AttributeValues& rig = a.train.weights;
  PT_ASSERT_OK_AND_ASSIGN(const AnalysisResult detected, runner->Analyze(a.train.mesh, {}));
  PT_ASSERT_OK_AND_ASSIGN(
      const AnalysisResult s,
      runner->Analyze(a.train.mesh, {}, AnalysisRole::kSource, nullptr, &rig));
  EXPECT_GT((detected.weights - rig).cwiseAbs().maxCoeff(), 0.1f);
  EXPECT_LT((s.weights - rig).cwiseAbs().maxCoeff(), 1e-5f);
  PT_ASSERT_OK_AND_ASSIGN(const AnalysisResult t,
                          runner->Analyze(b.test.mesh, {}, AnalysisRole::kTarget));
  PT_ASSERT_OK_AND_ASSIGN(const RunnerResult r, runner->Transfer(*s.analysis, *t.analysis, {}));
  EXPECT_LT((r.weights - rig).cwiseAbs().maxCoeff(), 1e-5f);
  // Rows within the tolerance are renormalised.
  AttributeValues near_one = rig;
  near_one.row(3) *= 1.0005f;
  PT_ASSERT_OK_AND_ASSIGN(
      const AnalysisResult renormalised,
      runner->Analyze(a.train.mesh, {}, AnalysisRole::kSource, nullptr, &near_one));
  EXPECT_NEAR(renormalised.weights.row(3).sum(), 1.0f, 1e-6f);

  auto refused = [&](const AttributeValues& w, AnalysisRole role, const char* says) {
    EXPECT_THAT(runner->Analyze(a.train.mesh, {}, role, nullptr, &w),
                StatusIs(absl::StatusCode::kInvalidArgument, ::testing::HasSubstr(says)));
  };
  refused(rig, AnalysisRole::kTarget, "a source's");
  refused(rig.topRows(rig.rows() - 1), AnalysisRole::kSource, "vertices");
  refused(rig.leftCols(3), AnalysisRole::kSource, "24 joints");
  AttributeValues negative = rig;
  negative(0, 0) -= 2.0f;
  negative(0, 1) += 2.0f;
  refused(negative, AnalysisRole::kSource, "negative");
  AttributeValues nan = rig;
  nan(1, 0) = std::nanf("");
  refused(nan, AnalysisRole::kSource, "NaN");
  AttributeValues half = rig;
  half.row(2) *= 0.5f;
  refused(half, AnalysisRole::kSource, "vertex 2's sum to 0.5");
}

// The surface fit moves noisy target keypoints so that the posed source overlays the
// target: for a target that is the source itself in another pose, the result then comes
// closer to the truth. Without steps it leaves the keypoints as they are.
TEST(SurfaceFit, BringsTheResultCloserToTheTargetsSurface) {
  const KinematicTree& tree = Humanoid24Tree();
  const synth::Character c = synth::BuildCharacter(tree, "fit", 31);
  const synth::Pose pose = synth::ClipPose(tree, "walk", 7, 30, 0.5, 1.0, 60.0);
  const synth::PosedMesh truth =
      synth::PoseRestMesh(tree, c.rest_joints, c.train.mesh.V, c.train.weights, pose);
  MeshAnalysis source, target;
  source.points = JointsToTensor(c.train.mesh.V).to(at::kFloat);
  source.keypoints = JointsToTensor(c.rest_joints).to(at::kFloat);
  target.points = JointsToTensor(truth.V).to(at::kFloat);
  const at::Tensor exact = JointsToTensor(truth.joints).to(at::kFloat);
  at::manual_seed(32);
  target.keypoints = exact + 0.04 * at::randn_like(exact);
  const at::Tensor weights = JointsToTensor(c.train.weights).to(at::kFloat);
  // The source posed by target keypoints k (no twists), against the truth.
  auto error = [&](const at::Tensor& k) {
    const JointRotations ik = InverseKinematics(tree, source.keypoints, k, at::Tensor());
    const at::Tensor joints = ForwardKinematics(tree, source.keypoints, ik.global);
    const at::Tensor posed = LinearBlendSkinning(
        source.points, weights, BoneTransforms(source.keypoints, ik.global, joints));
    return PointwiseMeshDistance(TensorToMatrix(posed).cast<float>(), truth.V).value();
  };
  SurfaceFitOptions options;
  EXPECT_TRUE(FitTargetKeypoints(tree, source, weights, target, {}, options)
                  .equal(target.keypoints));
  options.steps = 60;
  const at::Tensor fitted = FitTargetKeypoints(tree, source, weights, target, {}, options);
  ASSERT_EQ(fitted.sizes(), target.keypoints.sizes());
  EXPECT_FALSE(fitted.requires_grad());
  const double before = error(target.keypoints), after = error(fitted), floor = error(exact);
  std::printf("PMD x1e4: noisy %.2f, fitted %.2f, exact keypoints %.2f\n", before * 1e4,
              after * 1e4, floor * 1e4);
  EXPECT_LT(after, 0.7 * before);
}

TEST(SurfaceFit, OptionsRefuseStepsOutOfRange) {
  SurfaceFitOptions options;
  EXPECT_TRUE(options.Validate().ok());
  options.steps = kMaxSurfaceFitSteps;
  EXPECT_TRUE(options.Validate().ok());
  options.steps = kMaxSurfaceFitSteps + 1;
  EXPECT_THAT(options.Validate(), StatusIs(absl::StatusCode::kInvalidArgument));
  options.steps = -1;
  EXPECT_THAT(options.Validate(), StatusIs(absl::StatusCode::kInvalidArgument));
  options.steps = 10;
  options.keypoint_weight = std::nan("");
  EXPECT_THAT(options.Validate(), StatusIs(absl::StatusCode::kInvalidArgument));
}

// A shipped model's result stands where the source does: its vertices surround the skeleton
// it was posed with (FK stands the root where the source's is), as the source's vertices
// surround the source's keypoints.
TEST(PoseTransferRunner, ResultStaysAroundItsSkeleton) {
  PT_ASSERT_OK_AND_ASSIGN(const std::unique_ptr<PoseTransferRunner> runner,
                          PoseTransferRunner::Load(POSETRANSFER_SOURCE_DIR "/models/humanoid/1",
                                                   {.threads = 1}));
  std::vector<Mesh> meshes;
  for (const char* name : {"src", "tgt"}) {
    PT_ASSERT_OK_AND_ASSIGN(
        const AttributedMesh m,
        ReadMeshFile(absl::StrCat(POSETRANSFER_SOURCE_DIR "/samples/humanoid_", name, ".obj")));
    meshes.push_back(m.mesh);
  }
  PT_ASSERT_OK_AND_ASSIGN(const RunnerResult r, runner->Transfer(meshes[0], meshes[1], {}));
  // Mean distance of the vertices V to their nearest bone of `joints`.
  auto mean_bone_distance = [&](const Vertices& V, const Keypoints& joints) {
    double sum = 0.0;
    for (Eigen::Index v = 0; v < V.rows(); ++v) {
      const Eigen::Vector3d p = V.row(v).cast<double>().transpose();
      double nearest = std::numeric_limits<double>::infinity();
      for (size_t j = 1; j < runner->joint_parents().size(); ++j) {
        const Eigen::Vector3d a = joints.row(runner->joint_parents()[j]).transpose();
        const Eigen::Vector3d b = joints.row(static_cast<Eigen::Index>(j)).transpose();
        const double t = std::clamp((p - a).dot(b - a) / std::max((b - a).squaredNorm(), 1e-12),
                                    0.0, 1.0);
        nearest = std::min(nearest, (p - (a + t * (b - a))).norm());
      }
      sum += nearest;
    }
    return sum / static_cast<double>(V.rows());
  };
  const double source = mean_bone_distance(meshes[0].V, r.source_keypoints);
  const double result = mean_bone_distance(r.V, r.result_keypoints);
  EXPECT_GT(source, 0.0);
  EXPECT_LT(result, 1.5 * source) << "source " << source;
}

// A few identities and pairs of each kind: enough to train and validate for some steps.
absl::Status GenerateSmallDataset(const std::string& dir) {
  synth::DatasetOptions data;
  data.train_humanoids = 2;
  data.train_quadrupeds = 1;
  data.test_humanoids = data.test_quadrupeds = 2;
  data.train_poses = 3;
  data.humanoid_pairs = data.quadruped_pairs = data.cross_resolution_pairs = 2;
  return synth::GenerateDataset(data, dir, nullptr);
}

// The quick preset on GenerateSmallDataset's data under `root` (root/data, published into
// root/models, checkpoints in root/work), one validation pair, one thread: a short run's
// configuration, to which each test adds its step budgets.
absl::StatusOr<TrainConfig> SmallRunConfig(const std::string& root) {
  PT_RETURN_IF_ERROR(GenerateSmallDataset(root + "/data"));
  PT_ASSIGN_OR_RETURN(TrainConfig config, PresetConfig("quick"));
  config.data = root + "/data";
  config.model_root = root + "/models";
  config.work_dir = root + "/work";
  config.validation_pairs = 1;
  config.threads = 1;
  return config;
}

// The manifest's command reproduces the run: values changed from the preset become flags.
TEST(Trainer, CommandNamesWhatDiffersFromThePreset) {
  PT_ASSERT_OK_AND_ASSIGN(TrainConfig config, PresetConfig("default"));
  config.data = "d";
  config.name = "q";
  config.species = "quadruped";
  EXPECT_EQ(TrainCommand(config),
            "posetransfer-train --preset default --data d --species quadruped --name q --seed 1");
  config.facing_steps = 3000;
  config.loss.cycle = 0;
  config.augment.surface_fraction = 0;
  EXPECT_EQ(TrainCommand(config),
            "posetransfer-train --preset default --data d --species quadruped --name q --seed 1 "
            "--facing_steps 3000 --surface_fraction 0 --cycle_weight 0");
  // The configuration of a model trained before the whole-model phase had its own rate.
  config.whole_learning_rate = 0;
  config.spike_factor = 0;
  EXPECT_EQ(TrainCommand(config),
            "posetransfer-train --preset default --data d --species quadruped --name q --seed 1 "
            "--facing_steps 3000 --whole_learning_rate 0 --spike_factor 0 --surface_fraction 0 "
            "--cycle_weight 0");
  config = *PresetConfig("default");
  config.data = "d";
  config.name = "q";
  config.net.keypoint_refinement = !config.net.keypoint_refinement;
  config.net.facing_check = true;
  config.init_from = "models/humanoid/1";
  config.loss.facing = 0;
  config.augment.head_cut = 0.25;
  config.augment.lower_crop = 0.125;
  config.extra_data = {"e1", "e2"};
  config.augment.extra_share = 0.5;
  EXPECT_EQ(TrainCommand(config),
            absl::StrCat("posetransfer-train --preset default --data d --species humanoid --name q --seed 1 "
                         "--keypoint_refinement ", config.net.keypoint_refinement ? 1 : 0,
                         " --facing_check 1 --init_from models/humanoid/1 --extra_data e1,e2"
                         " --head_cut 0.25 --lower_crop 0.125 --extra_share 0.5 --facing_weight 0"));
  EXPECT_THAT(config.Validate(), IsOk());
  config.augment.extra_share = 1.5;
  EXPECT_THAT(config.Validate(), StatusIs(absl::StatusCode::kInvalidArgument));
  config.augment.extra_share = 1;
  config.extra_data.clear();
  EXPECT_THAT(config.Validate(),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::HasSubstr("extra_data")));
  // The self term from labelled keypoints: named when set, in the JSON only when set.
  config = *PresetConfig("default");
  config.data = "d";
  config.name = "q";
  EXPECT_EQ(config.ToJson().find("labelled_self"), std::string::npos);
  config.loss.labelled_self = 20;
  EXPECT_EQ(TrainCommand(config), "posetransfer-train --preset default --data d --species humanoid "
                                  "--name q --seed 1 --labelled_self_weight 20");
  EXPECT_EQ(nlohmann::json::parse(config.ToJson())["loss"]["labelled_self"], 20.0);
  EXPECT_EQ(config.ToJson().find("freeze_detector"), std::string::npos);
  config.freeze_detector = true;
  config.facing_steps = 0;
  EXPECT_THAT(TrainCommand(config), ::testing::EndsWith(" --freeze_detector --labelled_self_weight 20"));
  EXPECT_EQ(nlohmann::json::parse(config.ToJson())["freeze_detector"], true);
  config.loss.labelled_self = -1;
  EXPECT_THAT(config.Validate(), StatusIs(absl::StatusCode::kInvalidArgument,
                                          ::testing::HasSubstr("labelled_self_weight")));
}

// Two posed meshes of one identity, as another data source writes them: ROOT/train/ID/.
void WriteIdentity(const std::string& root, const std::string& id, const std::string& tree) {
  for (int p = 0; p < 2; ++p) {
    AttributedMesh mesh;
    mesh.mesh = ::posetransfer::testing::Icosphere(1);
    MeshLabels labels;
    labels.identity = id;
    labels.species = "humanoid";
    labels.tree = tree;
    labels.resolution = "train";
    labels.pose = absl::StrCat("frame#", p);
    labels.keypoints = Keypoints::Zero(24, 3);
    const std::string dir = absl::StrCat(root, "/train/", id);
    std::filesystem::create_directories(dir);
    ASSERT_TRUE(WriteMeshRecord(absl::StrCat(dir, "/000", p), mesh, labels, {}).ok());
  }
}

// --extra_data roots add their identities after the data set's own; a second copy of an
// identity, another tree or a missing root is refused.
TEST(TrainingSet, ExtraRootsAddIdentities) {
  const std::string root = TempDir("extra_roots");
  ASSERT_TRUE(GenerateSmallDataset(root + "/data").ok());
  PT_ASSERT_OK_AND_ASSIGN(const TrainingSet own, TrainingSet::Load(root + "/data", "humanoid"));
  WriteIdentity(root + "/extra", "z_one", "humanoid-24");
  PT_ASSERT_OK_AND_ASSIGN(const TrainingSet both,
                          TrainingSet::Load(root + "/data", "humanoid", {root + "/extra"}));
  ASSERT_EQ(both.identities.size(), own.identities.size() + 1);
  EXPECT_EQ(both.identities.back().id, "z_one");
  EXPECT_EQ(both.identities.back().poses.size(), 2u);
  EXPECT_EQ(both.identities.front().id, own.identities.front().id);

  WriteIdentity(root + "/copy", own.identities.front().id, "humanoid-24");
  EXPECT_THAT(TrainingSet::Load(root + "/data", "humanoid", {root + "/copy"}).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::HasSubstr("two training roots")));
  WriteIdentity(root + "/other_tree", "z_two", "quadruped-26");
  EXPECT_THAT(TrainingSet::Load(root + "/data", "humanoid", {root + "/other_tree"}).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::HasSubstr("quadruped-26")));
  EXPECT_THAT(TrainingSet::Load(root + "/data", "humanoid", {root + "/missing"}).status(),
              StatusIs(absl::StatusCode::kNotFound));
  std::filesystem::remove_all(root);
}

// AugmentOptions::extra_share draws that share of the quadruples' identities from the
// extra roots: all of them at 1, none at 0, some of each at 0.5. A group of one identity
// cannot fill both sides of a quadruple; the second side then comes from the whole set.
TEST(TrainingSet, ExtraShareDrawsFromTheExtraRoots) {
  const std::string root = TempDir("extra_share");
  ASSERT_TRUE(GenerateSmallDataset(root + "/data").ok());
  WriteIdentity(root + "/extra", "z_one", "humanoid-24");
  PT_ASSERT_OK_AND_ASSIGN(const TrainingSet one,
                          TrainingSet::Load(root + "/data", "humanoid", {root + "/extra"}));
  WriteIdentity(root + "/extra", "z_two", "humanoid-24");
  PT_ASSERT_OK_AND_ASSIGN(const TrainingSet two,
                          TrainingSet::Load(root + "/data", "humanoid", {root + "/extra"}));
  PT_ASSERT_OK_AND_ASSIGN(const TrainingSet own, TrainingSet::Load(root + "/data", "humanoid"));
  EXPECT_EQ(own.extra_begin, own.identities.size());
  ASSERT_EQ(two.extra_begin, own.identities.size());
  ASSERT_EQ(two.identities.size(), own.identities.size() + 2);
  // The extra identities are spheres with every keypoint at one place; the generated
  // bodies' keypoints spread out. Counts, per side of each quadruple, the extra ones.
  auto extra_sides = [](const TrainingBatch& batch, int* both) {
    int extra = 0;
    *both = 0;
    for (int64_t b = 0; b < batch.keypoints[0].size(0); ++b) {
      int here = 0;
      for (int role : {0, 2}) {
        const at::Tensor k = batch.keypoints[role][b];
        if ((k - k[0]).abs().max().item<float>() < 1e-6f) ++here;
      }
      extra += here;
      *both += here == 2 ? 1 : 0;
    }
    return extra;
  };
  std::mt19937_64 rng(5);
  AugmentOptions augment;
  int both = 0;
  augment.extra_share = 1;
  EXPECT_EQ(extra_sides(SampleBatch(two, 32, 64, augment, rng), &both), 64);
  EXPECT_EQ(both, 32);
  augment.extra_share = 0;
  EXPECT_EQ(extra_sides(SampleBatch(two, 32, 64, augment, rng), &both), 0);
  augment.extra_share = 0.5;
  const int half = extra_sides(SampleBatch(two, 32, 64, augment, rng), &both);
  EXPECT_GT(half, 16);
  EXPECT_LT(half, 48);
  augment.extra_share = 1;
  EXPECT_EQ(extra_sides(SampleBatch(one, 32, 64, augment, rng), &both), 32);
  EXPECT_EQ(both, 0);
  std::filesystem::remove_all(root);
}

// A second run on a work dir in use is refused before it touches anything; once the
// first is gone, the run goes on (to find no data here).
TEST(Trainer, RefusesAWorkDirInUse) {
  const std::string dir = TempDir("busy_work_dir");
  std::filesystem::create_directories(dir);
  PT_ASSERT_OK_AND_ASSIGN(TrainConfig config, PresetConfig("quick"));
  config.data = dir + "/no-data";
  config.species = "humanoid";
  config.work_dir = dir;
  {
    PT_ASSERT_OK_AND_ASSIGN(std::unique_ptr<FileLock> held, FileLock::Acquire(dir + "/lock.rank0"));
    const absl::Status busy = Train(config, nullptr).status();
    EXPECT_THAT(busy, StatusIs(absl::StatusCode::kFailedPrecondition));
    EXPECT_TRUE(absl::StrContains(busy.message(), "--work_dir " + dir)) << busy;
  }
  EXPECT_THAT(Train(config, nullptr).status(), StatusIs(absl::StatusCode::kNotFound));
  std::filesystem::remove_all(dir);
}

// --init_from copies the parameters a published version shares with the new network and
// leaves a new stage's alone; another tree or other widths are refused.
TEST(Trainer, InitFromCopiesSharedParametersOnly) {
  const std::string root = TempDir("init_from");
  PoseTransferNet published(Humanoid24Tree(), PoseTransferNetOptions{16, 32, 32});
  PT_ASSERT_OK_AND_ASSIGN(const PublishedModel v, PublishModelVersion(root, "h", published, "{}", "{}"));
  PoseTransferNetOptions options{16, 32, 32};
  options.keypoint_refinement = true;
  PoseTransferNet net(Humanoid24Tree(), options);
  const at::Tensor fresh_head = net->named_parameters()["keypoint_refine_head.0.weight"].clone();
  PT_ASSERT_OK_AND_ASSIGN(const std::string said, CopyParametersFrom(net, v.directory));
  EXPECT_THAT(said, ::testing::StartsWith("initialised 52 of 58 parameters from " + v.directory));
  EXPECT_THAT(said, ::testing::HasSubstr("new: keypoint_refine_head.0.weight"));
  const auto source = published->named_parameters();
  for (const auto& p : net->named_parameters()) {
    if (absl::StartsWith(p.key(), "keypoint_refine_head")) continue;
    EXPECT_TRUE(at::equal(p.value(), source[p.key()])) << p.key();
  }
  EXPECT_TRUE(at::equal(net->named_parameters()["keypoint_refine_head.0.weight"], fresh_head));

  PoseTransferNet wider(Humanoid24Tree(), PoseTransferNetOptions{16, 64, 32});
  EXPECT_THAT(CopyParametersFrom(wider, v.directory), StatusIs(absl::StatusCode::kInvalidArgument));
  PoseTransferNet quadruped(Quadruped26Tree(), PoseTransferNetOptions{16, 32, 32});
  EXPECT_THAT(CopyParametersFrom(quadruped, v.directory),
              StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(CopyParametersFrom(net, root + "/h/7"), StatusIs(absl::StatusCode::kNotFound));
  std::filesystem::remove_all(root);
}

// freeze_detector: a fine-tune from a published version (label and whole-model phases,
// with the labelled self term) leaves every parameter of the facing network and the
// keypoint detector exactly as published and trains the skinning, twist and refinement
// networks; a facing warm-up with it is refused.
TEST(Trainer, FrozenDetectorKeepsHowAMeshIsRead) {
  const std::string root = TempDir("freeze");
  PT_ASSERT_OK_AND_ASSIGN(TrainConfig config, SmallRunConfig(root));
  config.facing_steps = 2;
  config.label_steps = 2;
  config.steps = 2;
  config.work_dir = root + "/work_start";
  config.validation_pairs = 0;  // none while training; the published metrics read one
  PT_ASSERT_OK_AND_ASSIGN(const PublishedModel start, Train(config, [](const std::string&) {}));
  {
    PT_ASSERT_OK_AND_ASSIGN(const LoadedModel model, LoadModelVersion(start.directory));
    const nlohmann::json metrics = nlohmann::json::parse(model.manifest_json).at("metrics");
    EXPECT_EQ(metrics.at("validation_pairs").get<int>(), 1);
    EXPECT_TRUE(std::isfinite(metrics.at("validation_pmd").get<double>()));
  }
  config.validation_pairs = 1;
  config.init_from = start.directory;
  config.freeze_detector = true;
  config.loss.labelled_self = 20;
  config.work_dir = root + "/work_frozen";
  EXPECT_THAT(config.Validate(), StatusIs(absl::StatusCode::kInvalidArgument,
                                          ::testing::HasSubstr("facing_steps 0")));
  config.facing_steps = 0;
  config.label_steps = 3;
  config.loss.skin = 0;
  EXPECT_THAT(config.Validate(), StatusIs(absl::StatusCode::kInvalidArgument,
                                          ::testing::HasSubstr("label_steps 0")));
  config.loss.skin = 0.4;
  config.steps = 5;
  PT_ASSERT_OK_AND_ASSIGN(const PublishedModel tuned, Train(config, [](const std::string&) {}));
  PT_ASSERT_OK_AND_ASSIGN(const LoadedModel before, LoadModelVersion(start.directory));
  PT_ASSERT_OK_AND_ASSIGN(const LoadedModel after, LoadModelVersion(tuned.directory));
  EXPECT_THAT(after.manifest_json, ::testing::HasSubstr("--freeze_detector"));
  const auto kept = before.net->named_parameters();
  std::set<std::string> moved;
  int frozen = 0;
  for (const auto& p : after.net->named_parameters()) {
    const std::string module = p.key().substr(0, p.key().find('.'));
    if (absl::StartsWith(module, "facing_") || absl::StartsWith(module, "keypoint_")) {
      ++frozen;
      EXPECT_TRUE(at::equal(p.value(), kept[p.key()])) << p.key();
    } else if (!at::equal(p.value(), kept[p.key()])) {
      moved.insert(module);
    }
  }
  EXPECT_GT(frozen, 0);
  for (const char* module : {"local_encoder", "global_encoder", "skin_head", "twist_head"}) {
    EXPECT_TRUE(moved.count(module)) << module;
  }
  std::filesystem::remove_all(root);
}

// The crop phase trains the crop refiner alone, from a version without one: every other
// parameter stays exactly as it was, the refiner moves, and the version runs it.
TEST(Trainer, CropPhaseTrainsOnlyTheCropRefiner) {
  const std::string root = TempDir("crops");
  PT_ASSERT_OK_AND_ASSIGN(TrainConfig config, SmallRunConfig(root));
  config.facing_steps = 2;
  config.label_steps = 2;
  config.steps = 2;
  config.work_dir = root + "/work_start";
  PT_ASSERT_OK_AND_ASSIGN(const PublishedModel start, Train(config, [](const std::string&) {}));
  config.init_from = start.directory;
  config.work_dir = root + "/work_crops";
  config.crop_steps = 100;
  config.learning_rate = 3e-3;
  EXPECT_THAT(config.Validate(), StatusIs(absl::StatusCode::kInvalidArgument,
                                          ::testing::HasSubstr("keypoint_crops")));
  config.net.keypoint_crops = true;
  EXPECT_THAT(config.Validate(), StatusIs(absl::StatusCode::kInvalidArgument,
                                          ::testing::HasSubstr("steps 0")));
  config.facing_steps = config.label_steps = config.steps = 0;
  config.freeze_detector = true;
  EXPECT_THAT(config.Validate(), StatusIs(absl::StatusCode::kInvalidArgument,
                                          ::testing::HasSubstr("freeze_detector")));
  config.freeze_detector = false;
  for (const auto& [share, rounds] : {std::pair{-0.1, 1}, {1.5, 1}, {0.5, 0}, {0.5, 5}}) {
    config.loss.crop_detected_share = share;
    config.loss.crop_rounds = rounds;
    EXPECT_THAT(config.Validate(), StatusIs(absl::StatusCode::kInvalidArgument,
                                            ::testing::HasSubstr(share == 0.5 ? "crop_rounds"
                                                                              : "crop_detected_share")))
        << share << " " << rounds;
  }
  config.loss.crop_detected_share = 0;
  config.loss.crop_rounds = 1;
  PT_ASSERT_OK_AND_ASSIGN(const PublishedModel tuned, Train(config, [](const std::string&) {}));
  PT_ASSERT_OK_AND_ASSIGN(const LoadedModel before, LoadModelVersion(start.directory));
  PT_ASSERT_OK_AND_ASSIGN(LoadedModel after, LoadModelVersion(tuned.directory));
  EXPECT_TRUE(after.net->options().keypoint_crops);
  EXPECT_THAT(after.manifest_json, ::testing::HasSubstr("--crop_steps 100"));
  EXPECT_THAT(after.manifest_json, ::testing::HasSubstr("--keypoint_crops 1"));
  const auto kept = before.net->named_parameters();
  int crop_parameters = 0;
  for (const auto& p : after.net->named_parameters()) {
    if (absl::StartsWith(p.key(), "keypoint_crop_")) {
      ++crop_parameters;
      ASSERT_EQ(kept.find(p.key()), nullptr) << p.key();
    } else {
      EXPECT_TRUE(at::equal(p.value(), kept[p.key()])) << p.key();
    }
  }
  EXPECT_GT(crop_parameters, 0);
  // On a batch of its own, the trained refiner is closer to the labels than the identity
  // (its last layer zeroed), the same noise for both.
  PT_ASSERT_OK_AND_ASSIGN(const TrainingSet set, TrainingSet::Load(config.data, "humanoid"));
  AugmentOptions augment;
  augment.dense_samples = kCropSamples;
  std::mt19937_64 rng(11);
  const TrainingBatch batch = SampleBatch(set, 8, 512, augment, rng);
  auto crop_loss = [&] {
    at::manual_seed(5);
    torch::NoGradGuard no_grad;
    return ComputeCropLosses(after.net, batch, config.loss).crop_keypoint.item<double>();
  };
  const double trained = crop_loss();
  {
    torch::NoGradGuard no_grad;
    for (auto& p : after.net->named_parameters()) {
      if (absl::StartsWith(p.key(), "keypoint_crop_head.4")) p.value().zero_();
    }
  }
  EXPECT_LT(trained, 0.95 * crop_loss());
  // The published version's transfers run the refiner: its keypoints differ from the
  // same version's with none.
  PT_ASSERT_OK_AND_ASSIGN(const AttributedMesh sample,
                          ReadMeshFile(POSETRANSFER_SOURCE_DIR "/samples/humanoid_src.obj"));
  auto keypoints = [&](int rounds) -> absl::StatusOr<Keypoints> {
    PT_ASSIGN_OR_RETURN(auto runner, PoseTransferRunner::Load(
                                         tuned.directory, {.keypoint_crop_rounds = rounds}));
    PT_ASSIGN_OR_RETURN(const AnalysisResult a, runner->Analyze(sample.mesh, {}));
    return a.keypoints;
  };
  PT_ASSERT_OK_AND_ASSIGN(const Keypoints with, keypoints(1));
  PT_ASSERT_OK_AND_ASSIGN(const Keypoints without, keypoints(0));
  EXPECT_GT((with - without).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_THAT(PoseTransferRunner::Load(tuned.directory, {.keypoint_crop_rounds = 5}).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::HasSubstr("keypoint_crop_rounds")));
  // Whole-model steps on the runner's keypoints from the refined version: refused in a run
  // of crop steps alone, published with the option in the manifest otherwise.
  config.init_from = tuned.directory;
  config.work_dir = root + "/work_runner";
  config.loss.runner_keypoints = true;
  EXPECT_THAT(config.Validate(), StatusIs(absl::StatusCode::kInvalidArgument,
                                          ::testing::HasSubstr("runner_keypoints")));
  config.crop_steps = 0;
  config.steps = 2;
  PT_ASSERT_OK_AND_ASSIGN(const PublishedModel runner_read,
                          Train(config, [](const std::string&) {}));
  PT_ASSERT_OK_AND_ASSIGN(const LoadedModel read, LoadModelVersion(runner_read.directory));
  EXPECT_THAT(read.manifest_json, ::testing::HasSubstr("--runner_keypoints"));
  EXPECT_THAT(read.manifest_json, ::testing::HasSubstr("\"runner_keypoints\": true"));
  // The bone-side check in training: refused without whole-model steps, published with it
  // in the manifest otherwise.
  config.loss.runner_keypoints = false;
  config.loss.bone_side_check = true;
  config.steps = 0;
  config.label_steps = 2;
  EXPECT_THAT(config.Validate(), StatusIs(absl::StatusCode::kInvalidArgument,
                                          ::testing::HasSubstr("bone_side_check")));
  config.label_steps = 0;
  config.steps = 2;
  config.work_dir = root + "/work_check";
  PT_ASSERT_OK_AND_ASSIGN(const PublishedModel check_read, Train(config, [](const std::string&) {}));
  PT_ASSERT_OK_AND_ASSIGN(const LoadedModel checked, LoadModelVersion(check_read.directory));
  EXPECT_THAT(checked.manifest_json, ::testing::HasSubstr("--train_bone_side_check"));
  EXPECT_THAT(checked.manifest_json, ::testing::HasSubstr("\"bone_side_check\": true"));
  std::filesystem::remove_all(root);
}

// Each phase starts at the full rate and decays x0.3 at 50, 70, 85 and 95% of itself; an
// empty phase is skipped.
TEST(Trainer, EachPhaseDecaysItsOwnLearningRate) {
  TrainConfig c;
  c.learning_rate = 1.0;
  c.facing_steps = 10;
  c.label_steps = 20;
  c.steps = 100;
  const double q = 0.3 * 0.3 * 0.3 * 0.3;
  EXPECT_DOUBLE_EQ(LearningRate(c, 0), 1.0);
  EXPECT_DOUBLE_EQ(LearningRate(c, 4), 1.0);
  EXPECT_DOUBLE_EQ(LearningRate(c, 5), 0.3);
  EXPECT_DOUBLE_EQ(LearningRate(c, 9), q);
  EXPECT_DOUBLE_EQ(LearningRate(c, 10), 1.0);
  EXPECT_DOUBLE_EQ(LearningRate(c, 20), 0.3);
  EXPECT_DOUBLE_EQ(LearningRate(c, 29), q);
  EXPECT_DOUBLE_EQ(LearningRate(c, 30), 1.0);
  EXPECT_DOUBLE_EQ(LearningRate(c, 100), 0.09);
  EXPECT_DOUBLE_EQ(LearningRate(c, 129), q);
  c.label_steps = 0;
  EXPECT_DOUBLE_EQ(LearningRate(c, 10), 1.0);
  EXPECT_DOUBLE_EQ(LearningRate(c, 60), 0.3);
  // The whole-model phase's own peak rate leaves the other phases alone.
  c.label_steps = 20;
  c.whole_learning_rate = 0.01;
  EXPECT_DOUBLE_EQ(LearningRate(c, 9), q);
  EXPECT_DOUBLE_EQ(LearningRate(c, 10), 1.0);
  EXPECT_DOUBLE_EQ(LearningRate(c, 29), q);
  EXPECT_DOUBLE_EQ(LearningRate(c, 30), 0.01);
  EXPECT_DOUBLE_EQ(LearningRate(c, 100), 0.01 * 0.09);
}

// The quick preset, shortened, end to end on a small generated data set: it trains,
// checkpoints, resumes, publishes a version that loads and transfers with finite output.
TEST(Trainer, QuickPresetTrainsResumesAndPublishes) {
  const std::string root = TempDir("train");
  PT_ASSERT_OK_AND_ASSIGN(TrainConfig config, SmallRunConfig(root));
  config.facing_steps = 10;
  config.label_steps = 10;
  config.steps = 20;
  config.checkpoint_every = 10;
  std::vector<std::string> first_lines;
  PT_ASSERT_OK_AND_ASSIGN(const PublishedModel first,
                          Train(config, [&](const std::string& l) { first_lines.push_back(l); }));
  EXPECT_EQ(first.version, 1);
  // The facing warm-up ends with the facing error on held-out meshes (both meshes of the
  // one validation pair), and the manifest keeps it.
  EXPECT_THAT(first_lines,
              ::testing::Contains(::testing::HasSubstr("facing on 2 held-out meshes")));
  PT_ASSERT_OK_AND_ASSIGN(const LoadedModel first_model, LoadModelVersion(first.directory));
  const nlohmann::json metrics = nlohmann::json::parse(first_model.manifest_json).at("metrics");
  EXPECT_GE(metrics.at("validation_facing_error_deg").get<double>(), 0.0);
  EXPECT_LE(metrics.at("validation_facing_error_deg").get<double>(), 180.0);
  EXPECT_GE(metrics.at("validation_facing_turned").get<double>(), 0.0);
  EXPECT_LE(metrics.at("validation_facing_turned").get<double>(), 1.0);
  EXPECT_TRUE(std::filesystem::exists(root + "/work/log.csv"));
  EXPECT_TRUE(std::filesystem::exists(root + "/work/loss_curve.png"));
  // Run again with the same configuration (as after a kill): it resumes from the
  // checkpoint at the last step instead of training from scratch.
  std::vector<std::string> lines;
  PT_ASSERT_OK_AND_ASSIGN(const PublishedModel second,
                          Train(config, [&](const std::string& l) { lines.push_back(l); }));
  EXPECT_EQ(second.version, 2);
  bool resumed = false;
  for (const std::string& l : lines) resumed |= l.find("at step 40") != std::string::npos;
  EXPECT_TRUE(resumed);
  // Each log row carries the gradient norm (before clipping) of its step.
  {
    std::ifstream csv(root + "/work/log.csv");
    std::string header, row, last;
    std::getline(csv, header);
    while (std::getline(csv, row)) last = row;
    const std::vector<std::string> names = absl::StrSplit(header, ',');
    const std::vector<std::string> cells = absl::StrSplit(last, ',');
    const auto column = std::find(names.begin(), names.end(), "grad_norm");
    ASSERT_NE(column, names.end()) << header;
    ASSERT_EQ(cells.size(), names.size()) << last;
    double grad_norm = 0;
    ASSERT_TRUE(absl::SimpleAtod(cells[static_cast<size_t>(column - names.begin())], &grad_norm));
    EXPECT_GT(grad_norm, 0.0);
    EXPECT_TRUE(std::isfinite(grad_norm));
  }
  // Where the facing warm-up and the label phase end, a copy of the checkpoint stays:
  // put back, the whole-model phase runs again from its start, here with a larger budget.
  EXPECT_TRUE(std::filesystem::exists(PhaseCheckpointPath(root + "/work", 10)));
  ASSERT_TRUE(std::filesystem::exists(PhaseCheckpointPath(root + "/work", 20)));
  std::filesystem::copy_file(PhaseCheckpointPath(root + "/work", 20), root + "/work/checkpoint.pt",
                             std::filesystem::copy_options::overwrite_existing);
  // Another learning rate and spike guard do not stop the resume. A guard that skips
  // every update over the median skips some of the last 10 steps (the first 20 of a
  // phase build its history), says so, and counts them in log.csv.
  config.steps = 30;
  config.whole_learning_rate = 2e-4;
  config.spike_factor = 1;
  lines.clear();
  PT_ASSERT_OK_AND_ASSIGN(const PublishedModel third,
                          Train(config, [&](const std::string& l) { lines.push_back(l); }));
  EXPECT_EQ(third.version, 3);
  EXPECT_THAT(lines, ::testing::Contains(::testing::HasSubstr("at step 20")));
  EXPECT_THAT(lines, ::testing::Contains(::testing::HasSubstr("step 50/50")));
  EXPECT_THAT(lines, ::testing::Contains(::testing::HasSubstr("skipped the update")));
  {
    std::ifstream csv(root + "/work/log.csv");
    std::string header, row;
    std::getline(csv, header);
    const std::vector<std::string> names = absl::StrSplit(header, ',');
    const auto column = std::find(names.begin(), names.end(), "skipped");
    ASSERT_NE(column, names.end()) << header;
    int64_t skipped = 0;
    while (std::getline(csv, row)) {
      const std::vector<std::string> cells = absl::StrSplit(row, ',');
      int64_t n = 0;
      ASSERT_TRUE(absl::SimpleAtoi(cells[static_cast<size_t>(column - names.begin())], &n)) << row;
      skipped += n;
    }
    EXPECT_GT(skipped, 0);
    EXPECT_LE(skipped, 10);
  }
  PT_ASSERT_OK_AND_ASSIGN(const LoadedModel third_model, LoadModelVersion(third.directory));
  EXPECT_DOUBLE_EQ(nlohmann::json::parse(third_model.manifest_json)
                       .at("training")
                       .at("whole_learning_rate")
                       .get<double>(),
                   2e-4);
  // A label-only fine-tune (no whole-model step) of the third version still validates
  // and publishes.
  TrainConfig labels_only = config;
  labels_only.work_dir = root + "/work_labels";
  labels_only.init_from = third.directory;
  labels_only.facing_steps = 0;
  labels_only.label_steps = 3;
  labels_only.steps = 0;
  lines.clear();
  PT_ASSERT_OK_AND_ASSIGN(const PublishedModel fourth,
                          Train(labels_only, [&](const std::string& l) { lines.push_back(l); }));
  EXPECT_EQ(fourth.version, 4);
  EXPECT_THAT(lines, ::testing::Contains(::testing::HasSubstr("step 3/3")));
  PT_ASSERT_OK_AND_ASSIGN(const LoadedModel fourth_model, LoadModelVersion(fourth.directory));
  const nlohmann::json fourth_metrics =
      nlohmann::json::parse(fourth_model.manifest_json).at("metrics");
  EXPECT_EQ(fourth_metrics.at("steps").get<int64_t>(), 3);
  EXPECT_GE(fourth_metrics.at("validation_pmd").get<double>(), 0.0);
  labels_only.label_steps = 0;
  EXPECT_THAT(Train(labels_only, nullptr).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::HasSubstr("at least 1")));
  PT_ASSERT_OK_AND_ASSIGN(auto runner, PoseTransferRunner::Load(second.directory, {.threads = 1}));
  const synth::Character a = synth::BuildCharacter(Humanoid24Tree(), "a", 5);
  PT_ASSERT_OK_AND_ASSIGN(const RunnerResult r, runner->Transfer(a.train.mesh, a.test.mesh, {}));
  EXPECT_TRUE(r.V.allFinite());
  std::filesystem::remove_all(root);
}

// The quick preset, as shipped, on a small data set (16 training humanoids: with fewer,
// its margin over the source is within the noise of which pairs are drawn): the
// published model transfers 24 held-out humanoid pairs better than leaving the source.
TEST(Trainer, QuickPresetBeatsTheSourceBaseline) {
  const std::string root = TempDir("beats");
  synth::DatasetOptions data;
  data.train_humanoids = 16;
  data.train_quadrupeds = 1;
  data.test_humanoids = 3;
  data.test_quadrupeds = 2;
  data.train_poses = 8;
  data.humanoid_pairs = 24;
  data.quadruped_pairs = data.cross_resolution_pairs = 1;
  ASSERT_TRUE(synth::GenerateDataset(data, root + "/data", nullptr).ok());
  PT_ASSERT_OK_AND_ASSIGN(TrainConfig config, PresetConfig("quick"));
  config.data = root + "/data";
  config.model_root = root + "/models";
  config.work_dir = root + "/work";
  config.threads = 1;
  PT_ASSERT_OK_AND_ASSIGN(const PublishedModel published, Train(config, nullptr));
  PT_ASSERT_OK_AND_ASSIGN(LoadedModel model, LoadModelVersion(published.directory));
  PT_ASSERT_OK_AND_ASSIGN(const double model_pmd,
                          ValidationPmd(model.net, root + "/data", "humanoid", 24));
  PT_ASSERT_OK_AND_ASSIGN(const TransferMethod source, BuiltinMethod("source"));
  PT_ASSERT_OK_AND_ASSIGN(const ListReport baseline,
                          EvaluateList(root + "/data", "humanoid", source));
  ASSERT_EQ(baseline.scored, 24);
  const double source_pmd = baseline.pmd;
  EXPECT_LT(model_pmd, source_pmd);
  std::printf("quick model PMD %.2f, source %.2f\n", model_pmd, source_pmd);
  std::filesystem::remove_all(root);
}

// posetransfer-train --config: the file sets the run, a flag on the command line wins,
// and a bad file is refused before anything runs.
TEST(Trainer, ConfigFileSetsTheRunAndFlagsOverrideIt) {
  const std::string root = TempDir("config");
  ASSERT_TRUE(GenerateSmallDataset(root + "/data").ok());
  const std::string config = root + "/train.json";
  ASSERT_TRUE(WriteFileAtomically(config, absl::StrCat(R"({"data": ")", root, R"(/data", "preset": "quick",
      "facing_steps": 1, "label_steps": 1, "steps": 2, "batch": 2, "threads": 1, "seed": 4,
      "model_root": ")", root, R"(/models", "name": "from_file", "work_dir": ")", root, R"(/work"})"))
                  .ok());
  const std::string binary = POSETRANSFER_TRAIN_BINARY;
  ASSERT_EQ(std::system((binary + " --config " + config + " --name from_flag > /dev/null 2>&1").c_str()), 0);
  PT_ASSERT_OK_AND_ASSIGN(const LoadedModel model, LoadModelVersion(root + "/models/from_flag/1"));
  EXPECT_THAT(model.manifest_json, ::testing::ContainsRegex("\"steps\": ?4[,}[:space:]]"));
  EXPECT_FALSE(std::filesystem::exists(root + "/models/from_file"));
  ASSERT_TRUE(WriteFileAtomically(config, R"({"stepz": 2})").ok());
  const int refused = std::system((binary + " --config " + config + " > /dev/null 2>&1").c_str());
  EXPECT_EQ(WEXITSTATUS(refused), 2);
  std::filesystem::remove_all(root);
}

// Two Gloo ranks on loopback, each with half of the global batch, end with the same
// parameters as one process with the whole batch (all three phases: facing, labels and
// the whole model).
TEST(Trainer, TwoGlooRanksMatchOneProcessWithTheCombinedBatch) {
  const std::string root = TempDir("ddp");
  ASSERT_TRUE(GenerateSmallDataset(root + "/data").ok());
  const std::string common = std::string(POSETRANSFER_TRAIN_BINARY) + " --data " + root +
                             "/data --preset quick --facing_steps 2 --label_steps 2 --steps 3 --batch 2" +
                             " --threads 1 --seed 3 --model_root " + root + "/models";
  const std::string quiet = " > /dev/null 2>&1";
  ASSERT_EQ(std::system((common + " --name single --work_dir " + root + "/single" + quiet).c_str()), 0);
  const std::string port = std::to_string(20000 + ::getpid() % 20000);
  const std::string ddp = common + " --name ddp --work_dir " + root + "/ddp --world_size 2" +
                          " --master_port " + port + " --rank ";
  ASSERT_EQ(std::system(("(" + ddp + "1" + quiet + " & " + ddp + "0" + quiet +
                         " && wait $! ) && wait").c_str()),
            0);
  PT_ASSERT_OK_AND_ASSIGN(const LoadedModel single, LoadModelVersion(root + "/models/single/1"));
  PT_ASSERT_OK_AND_ASSIGN(const LoadedModel ranks, LoadModelVersion(root + "/models/ddp/1"));
  at::manual_seed(3);
  PoseTransferNet init(**StandardTree(single.tree), PoseTransferNetOptions{32, 128, 64});
  const auto a = single.net->named_parameters(), b = ranks.net->named_parameters(),
             c = init->named_parameters();
  ASSERT_EQ(a.size(), b.size());
  double diff = 0, moved = 0, diff_sum = 0;
  int64_t count = 0;
  for (const auto& p : a) {
    const at::Tensor d = (p.value() - b[p.key()]).abs();
    diff = std::max(diff, d.max().item<double>());
    diff_sum += d.sum().item<double>();
    count += d.numel();
    moved = std::max(moved, (p.value() - c[p.key()]).abs().max().item<double>());
  }
  EXPECT_GT(moved, 1e-3);  // training did change the weights
  // Float summation order differs; AdamW turns a rounding difference of a near-zero
  // gradient into up to a learning rate of movement, so single weights may differ by a
  // fraction of what training moved them, the bulk by rounding only. A rank that skipped
  // the all-reduce moves almost every weight differently.
  EXPECT_LT(diff, 0.25 * moved);
  EXPECT_LT(diff_sum / count, 1e-6);
  std::filesystem::remove_all(root);
}

}  // namespace
}  // namespace posetransfer::pipeline
