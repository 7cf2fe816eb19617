// The vote check of the facing: its rule, its wiring into Analyze, and the premise it
// rests on (a shipped detector reads unseen bodies more sharply from the front).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <vector>

#include <ATen/ATen.h>
#include <gtest/gtest.h>
#include <torch/nn.h>

#include "pipeline/geometry/canonical_frame.h"
#include "pipeline/inference/transfer_with_network.h"
#include "pipeline/kinematics/tensor_convert.h"
#include "pipeline/model/model_repository.h"
#include "pipeline/model/pose_transfer_net.h"
#include "pipeline/skeleton/standard_trees.h"
#include "tests/testing/unseen_characters.h"

namespace posetransfer::pipeline {
namespace {

// Facing log-probabilities (1, kFacingBins) with `best` holding most of the mass and the
// bin opposite it `ratio` times as much; every other bin 1e-6 of it.
at::Tensor TwoPeaks(int64_t best, double ratio) {
  at::Tensor p = at::full({1, kFacingBins}, 1e-6, at::kDouble);
  p[0][best] = 1.0;
  p[0][(best + kFacingBins / 2) % kFacingBins] = ratio;
  return (p / p.sum()).log();
}

TEST(FacingVote, TurnsWhereTheOppositeIsPlausibleAndTheVotesClearlyPreferIt) {
  struct Case {
    double ratio, gain;
    bool turn;
  };
  // kFacingVoteWeight 12: log(0.5) + 12 x 0.1 > 0 > log(0.5) + 12 x 0.05.
  // Under kFacingOppositeRatio (0.05) nothing turns.
  const std::vector<Case> cases = {{0.5, 0.1, true},  {0.5, 0.05, false}, {0.06, 0.3, true},
                                   {0.06, 0.2, false}, {0.03, 2.0, false}, {0.9, -0.01, false}};
  for (const Case& c : cases) {
    const at::Tensor log_p = TwoPeaks(5, c.ratio);
    // The other bins' 1e-6 each (two beside each peak) are in the windows too.
    EXPECT_NEAR(OppositeFacingLogRatio(log_p).item<double>(),
                std::log((c.ratio + 2e-6) / (1 + 2e-6)), 1e-6);
    EXPECT_EQ(TurnByVotes(log_p, at::full({1}, c.gain, at::kDouble)).item<bool>(), c.turn)
        << "ratio " << c.ratio << ", gain " << c.gain;
  }
}

TEST(FacingVote, GainChangesSignWhenTheFacingTurnsRound) {
  at::manual_seed(3);
  PoseTransferNet net(Humanoid24Tree(), PoseTransferNetOptions{16, 32, 32});
  net->eval();
  torch::NoGradGuard no_grad;
  const at::Tensor points = at::randn({2, 400, 3}) * at::tensor({0.2f, 0.8f, 0.1f});
  const at::Tensor facing = at::tensor({1.0f, 0.0f, 0.6f, -0.8f}).view({2, 2});
  const at::Tensor gain = net->FacingVoteGain(points, facing);
  ASSERT_EQ(gain.sizes().vec(), std::vector<int64_t>{2});
  EXPECT_TRUE(at::allclose(net->FacingVoteGain(points, -facing), -gain, 1e-4, 1e-5));
  EXPECT_GT(gain.abs().min().item<double>(), 0.0);
}

// Untrained networks (seeded), whose facing network finds every yaw about as likely:
// Analyze turns an estimate round exactly where TurnByVotes says so, and then detects the
// keypoints as for the given opposite facing. Both outcomes occur among the seeds.
TEST(FacingVote, AnalyzeTurnsExactlyWhereTheRuleSays) {
  torch::NoGradGuard no_grad;
  int turned = 0, kept = 0;
  for (uint64_t seed = 0; seed < 12; ++seed) {
    at::manual_seed(seed);
    PoseTransferNet net(Humanoid24Tree(), PoseTransferNetOptions{16, 32, 32});
    net->eval();
    const at::Tensor points = at::randn({1, 300, 3}) * at::tensor({0.2f, 0.8f, 0.1f});
    net->set_facing_vote_check(false);
    const MeshAnalysis plain = net->Analyze(points, at::Tensor(), false);
    net->set_facing_vote_check(true);
    const MeshAnalysis checked = net->Analyze(points, at::Tensor(), false);
    const at::Tensor gain = net->FacingVoteGain(points, plain.facing);
    const bool turn = TurnByVotes(plain.facing_logits, gain).item<bool>();
    const at::Tensor expected = turn ? -plain.facing : plain.facing;
    EXPECT_TRUE(at::allclose(checked.facing, expected, 1e-5, 1e-6)) << "seed " << seed;
    // The gain the analysis keeps is at the facing it used.
    EXPECT_FALSE(plain.facing_vote_gain.defined());
    EXPECT_TRUE(at::allclose(checked.facing_vote_gain, turn ? -gain : gain, 1e-5, 1e-6))
        << "seed " << seed;
    EXPECT_TRUE(at::allclose(checked.keypoints,
                             turn ? net->Analyze(points, expected, false).keypoints
                                  : plain.keypoints,
                             1e-5, 1e-6))
        << "seed " << seed;
    (turn ? turned : kept) += 1;
  }
  std::printf("vote check: %d of 12 estimates turned round\n", turned);
  EXPECT_GT(turned, 0);
  EXPECT_GT(kept, 0);
}

// What the check relies on: the shipped humanoid detector, on generated characters it
// was not trained on, in sampled poses, reads each body more sharply from its labelled
// front than from behind (a negative gain at the labelled facing).
// The shipped humanoid model's network (eval mode, as LoadModelVersion returns it).
absl::StatusOr<PoseTransferNet> ShippedHumanoidNet() {
  absl::StatusOr<LoadedModel> loaded =
      LoadModelVersion(POSETRANSFER_SOURCE_DIR "/models/humanoid/17");
  if (!loaded.ok()) return loaded.status();
  return loaded->net;
}

// What `net` reads of an unseen mesh (+Y up), and the rig's facing (1, 2): the canonical
// frame of a +Y-up mesh only moves and scales it, so the yaw is the rig's.
struct ReadMesh {
  NetworkInputs in;
  at::Tensor label;
};
ReadMesh Read(const PoseTransferNet& net, const testing::UnseenMesh& u) {
  absl::StatusOr<CanonicalFrame> frame = FitCanonicalFrame(u.mesh.V, UpAxis::kPlusY);
  EXPECT_TRUE(frame.ok()) << frame.status();
  return {CanonicalInputs(net, u.mesh, *frame),
          FacingFromJoints(net->tree(), JointsToTensor(u.joints).to(at::kFloat))};
}

TEST(FacingVote, ShippedDetectorReadsUnseenBodiesSharperFromTheFront) {
  absl::StatusOr<PoseTransferNet> shipped = ShippedHumanoidNet();
  ASSERT_TRUE(shipped.ok()) << shipped.status();
  PoseTransferNet net = *shipped;
  torch::NoGradGuard no_grad;
  const std::vector<testing::UnseenMesh> meshes =
      testing::UnseenPosedMeshes(net->tree(), 4, 2, /*first_seed=*/950, /*pose_seed=*/78);
  int sharper_from_front = 0;
  for (size_t i = 0; i < meshes.size(); ++i) {
    const ReadMesh r = Read(net, meshes[i]);
    const double gain = net->FacingVoteGain(r.in.points, r.label, r.in.samples).item<double>();
    std::printf("mesh %zu: gain at the labelled facing %.3f\n", i, gain);
    sharper_from_front += gain < 0;
  }
  EXPECT_EQ(sharper_from_front, static_cast<int>(meshes.size()));
}

// The check on 200 meshes of 50 generated characters that no data set holds, in sampled
// poses: of the shipped model's facing estimates a half turn off the labelled facing
// (FacingFromJoints of the rig) it turns some round, and it turns fewer right ones wrong
// than it mends (humanoid/16: 5 off, 3 mended, none broken; humanoid/17: 3 off, 3
// mended, 1 broken).
TEST(FacingVote, MendsMoreHalfTurnsOfUnseenBodiesThanItBreaks) {
  absl::StatusOr<PoseTransferNet> shipped = ShippedHumanoidNet();
  ASSERT_TRUE(shipped.ok()) << shipped.status();
  PoseTransferNet net = *shipped;
  torch::NoGradGuard no_grad;
  int off_without = 0, mended = 0, broken = 0;
  for (const testing::UnseenMesh& u :
       testing::UnseenPosedMeshes(net->tree(), 50, 4, /*first_seed=*/5000, /*pose_seed=*/100)) {
    const ReadMesh r = Read(net, u);
    bool off[2];
    for (int check = 0; check < 2; ++check) {
      net->set_facing_vote_check(check == 1);
      const MeshAnalysis m = net->Analyze(r.in.points, at::Tensor(), false, r.in.samples);
      off[check] = (m.facing * r.label).sum().item<double>() < 0;  // over 90 degrees off
    }
    off_without += off[0];
    mended += off[0] && !off[1];
    broken += !off[0] && off[1];
  }
  std::printf("half turns off: %d of 200 without the check; mended %d, broken %d\n",
              off_without, mended, broken);
  EXPECT_GT(mended, 0);
  EXPECT_LT(broken, mended);
}

}  // namespace
}  // namespace posetransfer::pipeline
