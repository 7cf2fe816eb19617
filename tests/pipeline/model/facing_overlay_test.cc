// The overlay check of a transfer's facing: its distance, its rule, its wiring into a
// transfer, and what it does for pairs of bodies the shipped model has never seen.
#include <cmath>
#include <cstdint>
#include <limits>
#include <cstdio>
#include <vector>

#include <ATen/ATen.h>
#include <Eigen/Core>
#include <gtest/gtest.h>
#include <torch/nn.h>

#include "pipeline/geometry/canonical_frame.h"
#include "pipeline/inference/transfer_with_network.h"
#include "pipeline/kinematics/tensor_convert.h"
#include "pipeline/model/facing_overlay.h"
#include "pipeline/model/joint_placement.h"
#include "pipeline/model/model_repository.h"
#include "pipeline/model/pose_transfer_net.h"
#include "pipeline/skeleton/standard_trees.h"
#include "tests/testing/unseen_characters.h"

namespace posetransfer::pipeline {
namespace {

TEST(FacingOverlay, DistanceIgnoresPlaceAndUnitAndSeesAPoseTurnedRound) {
  at::manual_seed(5);
  // An elongated cloud with a bump on one side: turned round, the bump is elsewhere.
  at::Tensor body = at::randn({1, 600, 3}) * at::tensor({0.2f, 0.8f, 0.1f});
  body.narrow(1, 0, 100).add_(at::tensor({0.6f, 0.3f, 0.0f}));
  EXPECT_NEAR(OverlayDistance(body, 1.0, body), 0.0, 1e-9);
  // The posed source in other units and elsewhere, its scale given: the same distance.
  const at::Tensor moved = body * 30.0 + at::tensor({4.0f, -2.0f, 7.0f});
  EXPECT_NEAR(OverlayDistance(moved, 1.0 / 30.0, body), 0.0, 1e-9);
  const at::Tensor turned = body * at::tensor({-1.0f, 1.0f, -1.0f});  // a half turn about +Y
  const double apart = OverlayDistance(turned, 1.0, body);
  EXPECT_GT(apart, 1e-4);
  EXPECT_NEAR(OverlayDistance(turned * 0.01, 500.0, body * 5.0), apart, 1e-4 * apart);
  // Symmetric in its two sets (at equal scale).
  EXPECT_NEAR(OverlayDistance(body, 1.0, turned), apart, 1e-9);
}

TEST(FacingOverlay, RuleWeighsTheFacingOddsAgainstTheOverlay) {
  // The gate is the vote check's: an opposite of kFacingOppositeRatio x the estimate, or
  // an estimate the vote check turned round.
  EXPECT_TRUE(OverlayCheckPlausible(1.0, kFacingOppositeRatio));
  EXPECT_FALSE(OverlayCheckPlausible(1.0, kFacingOppositeRatio * 0.99));
  EXPECT_TRUE(OverlayCheckPlausible(0.2, 0.8));
  EXPECT_FALSE(OverlayCheckPlausible(0.0, 0.0));
  // The facing network's odds, and the vote check's gain at the facing used.
  EXPECT_NEAR(HalfTurnLogOdds(0.8, 0.2, 0.0), std::log(0.25), 1e-12);
  EXPECT_NEAR(HalfTurnLogOdds(0.8, 0.2, 0.1), std::log(0.25) + kFacingVoteWeight * 0.1, 1e-12);
  EXPECT_EQ(HalfTurnLogOdds(0.8, 0.0, 0.0), -std::numeric_limits<double>::infinity());
  EXPECT_EQ(HalfTurnLogOdds(0.0, 0.2, 0.0), std::numeric_limits<double>::infinity());
  // log-odds + kFacingOverlayWeight (4) x log(d / d_turned) > 0.
  const double odds = std::log(0.1 / 0.9);  // -2.197
  EXPECT_TRUE(TurnByOverlay(odds, std::exp(0.6), 1.0));
  EXPECT_FALSE(TurnByOverlay(odds, std::exp(0.5), 1.0));
  EXPECT_FALSE(TurnByOverlay(0.0, 0.9, 1.0));  // even odds: the closer overlay wins
  EXPECT_TRUE(TurnByOverlay(0.0, 1.1, 1.0));
  EXPECT_FALSE(TurnByOverlay(-std::numeric_limits<double>::infinity(), 1e9, 1.0));
  EXPECT_FALSE(TurnByOverlay(odds, std::nan(""), 1.0));
  EXPECT_FALSE(TurnByOverlay(odds, 1.0, 0.0));
}

// What an analysis outside the runner reads of `mesh` (+Y up) with `facing` (1, 2;
// undefined: estimated), as AnalyzeWithNetwork does: the networks, then joint placement.
struct Reading {
  CanonicalFrame frame;
  MeshAnalysis m;
};
Reading Read(PoseTransferNet& net, const Mesh& mesh, const at::Tensor& facing, bool source) {
  Reading r{*FitCanonicalFrame(mesh.V, UpAxis::kPlusY), {}};
  const NetworkInputs in = CanonicalInputs(net, mesh, r.frame);
  r.m = net->Analyze(in.points, facing, source, in.samples);
  PlaceJointsFromWeights(*net, r.m, net->joint_placement_rounds());
  return r;
}

Keypoints ClientKeypoints(const Reading& r) {
  return FromCanonical(TensorToMatrix(r.m.keypoints).cast<float>(), r.frame).cast<double>();
}

// Untrained networks (seeded), whose facing network finds every yaw about as likely, so
// every pair is checked: a transfer reads its target turned round exactly where
// TurnByOverlay says so for the two readings' results, and then transfers from the
// turned reading and reports its facing. Both outcomes occur among the seeds. The
// transfers make no surface fit, so the target keypoints they report are a reading's.
TEST(FacingOverlay, TransferReadsTheTargetTurnedRoundExactlyWhereTheRuleSays) {
  const std::vector<testing::UnseenMesh> meshes =
      testing::UnseenPosedMeshes(Humanoid24Tree(), 2, 1, /*first_seed=*/970, /*pose_seed=*/9);
  torch::NoGradGuard no_grad;
  int turned = 0, kept = 0;
  for (uint64_t seed = 0; seed < 8; ++seed) {
    at::manual_seed(seed);
    PoseTransferNet net(Humanoid24Tree(), PoseTransferNetOptions{16, 32, 32});
    net->eval();
    // The rule below reads the skinning network's weights as they are.
    net->set_bone_side_check(false);
    const absl::StatusOr<AnalysisResult> s = AnalyzeWithNetwork(net, meshes[0].mesh, {});
    const absl::StatusOr<AnalysisResult> t =
        AnalyzeWithNetwork(net, meshes[1].mesh, {}, AnalysisRole::kTarget);
    ASSERT_TRUE(s.ok() && t.ok()) << s.status() << t.status();
    ASSERT_TRUE(OverlayCheckPlausible(t->facing.probability, t->facing.opposite))
        << "seed " << seed;
    // The rule, computed here from readings made as the runner makes them.
    const Reading source = Read(net, meshes[0].mesh, at::Tensor(), true);
    const at::Tensor weights = net->Skin(source.m);
    const Reading estimate = Read(net, meshes[1].mesh, at::Tensor(), false);
    const Reading opposite = Read(net, meshes[1].mesh, -estimate.m.facing, false);
    auto distance = [&](const Reading& target) {
      return PosedOverlayDistance(net, source.m, weights, target.m);
    };
    const at::Tensor& gain = estimate.m.facing_vote_gain;
    const double log_odds = HalfTurnLogOdds(t->facing.probability, t->facing.opposite,
                                            gain.defined() ? gain.item<double>() : 0.0);
    const bool turn = TurnByOverlay(log_odds, distance(estimate), distance(opposite));
    const TransferOptions no_fit{.fit_steps = 0};
    const absl::StatusOr<RunnerResult> r =
        TransferWithNetwork(net, *s->analysis, *t->analysis, no_fit);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_TRUE(r->target_keypoints.isApprox(ClientKeypoints(turn ? opposite : estimate), 1e-5))
        << "seed " << seed;
    EXPECT_TRUE(r->target_facing.forward.isApprox(turn ? -t->facing.forward : t->facing.forward,
                                                  1e-9));
    EXPECT_EQ(r->target_facing.opposite > r->target_facing.probability,
              turn != (t->facing.opposite > t->facing.probability));
    // Without the check: the estimate.
    net->set_facing_overlay_check(false);
    const absl::StatusOr<RunnerResult> plain =
        TransferWithNetwork(net, *s->analysis, *t->analysis, no_fit);
    ASSERT_TRUE(plain.ok()) << plain.status();
    EXPECT_TRUE(plain->target_keypoints.isApprox(ClientKeypoints(estimate), 1e-5));
    EXPECT_EQ(plain->target_facing.forward, t->facing.forward);
    (turn ? turned : kept) += 1;
  }
  std::printf("overlay check: %d of 8 targets read turned round\n", turned);
  EXPECT_GT(turned, 0);
  EXPECT_GT(kept, 0);
}

// The rig's facing of an unseen mesh (FacingFromJoints; its +Y-up canonical frame only
// moves and scales it) as a forward direction (sin, 0, cos) in the mesh's frame.
Eigen::Vector3d RigForward(const KinematicTree& tree, const testing::UnseenMesh& u) {
  const at::Tensor f = FacingFromJoints(tree, JointsToTensor(u.joints).to(at::kFloat));
  return Eigen::Vector3d(f[0][1].item<double>(), 0.0, f[0][0].item<double>());
}

// The check on 1,000 pairs of generated characters that no data set holds, in sampled
// poses (each of 250 characters' 4 meshes the source of a transfer onto the next
// character's mesh of the same draw). A pair's facings are a half turn apart when exactly
// one of the two, as the shipped model reads them, is over 90 degrees off its rig's. The
// check only reads pairs whose target's estimate it finds ambiguous (OverlayCheckPlausible;
// every other pair is transferred as without it): of those a half turn apart it mends
// some, and it breaks fewer than it mends (humanoid/17: 10 of 1,000 apart, 3 mended,
// 1 broken).
TEST(FacingOverlay, MendsMoreHalfTurnsBetweenUnseenBodiesThanItBreaks) {
  absl::StatusOr<LoadedModel> loaded =
      LoadModelVersion(POSETRANSFER_SOURCE_DIR "/models/humanoid/17");
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  PoseTransferNet net = loaded->net;
  const int poses = 20;
  const std::vector<testing::UnseenMesh> meshes = testing::UnseenPosedMeshes(
      net->tree(), 1000 / poses, poses, /*first_seed=*/6000, /*pose_seed=*/200);
  // Every mesh read as a target (the facing does not depend on the role) and whether its
  // facing is off.
  std::vector<AnalysisResult> targets;
  std::vector<bool> off;
  for (const testing::UnseenMesh& u : meshes) {
    absl::StatusOr<AnalysisResult> a = AnalyzeWithNetwork(net, u.mesh, {}, AnalysisRole::kTarget);
    ASSERT_TRUE(a.ok()) << a.status();
    off.push_back(a->facing.forward.dot(RigForward(net->tree(), u)) < 0);
    targets.push_back(*std::move(a));
  }
  int apart = 0, checked = 0, mended = 0, broken = 0;
  for (size_t i = 0; i < meshes.size(); ++i) {
    const size_t j = (i + poses) % meshes.size();
    apart += off[i] != off[j];
    const FacingReport& f = targets[j].facing;
    if (!OverlayCheckPlausible(f.probability, f.opposite)) continue;
    ++checked;
    absl::StatusOr<AnalysisResult> source = AnalyzeWithNetwork(net, meshes[i].mesh, {});
    ASSERT_TRUE(source.ok()) << source.status();
    EXPECT_EQ(source->facing.forward, targets[i].facing.forward);
    const absl::StatusOr<RunnerResult> r =
        TransferWithNetwork(net, *source->analysis, *targets[j].analysis, {});
    ASSERT_TRUE(r.ok()) << r.status();
    const bool target_off = r->target_facing.forward.dot(RigForward(net->tree(), meshes[j])) < 0;
    const bool apart_after = off[i] != target_off;
    mended += off[i] != off[j] && !apart_after;
    broken += off[i] == off[j] && apart_after;
  }
  std::printf("pairs a half turn apart: %d of %zu; %d checked; mended %d, broken %d\n", apart,
              meshes.size(), checked, mended, broken);
  EXPECT_GT(mended, 0);
  EXPECT_LT(broken, mended);
}

}  // namespace
}  // namespace posetransfer::pipeline
