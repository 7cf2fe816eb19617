#include "pipeline/train/losses.h"

#include <ATen/ATen.h>

#include "pipeline/model/bone_side_check.h"
#include "pipeline/model/joint_placement.h"
#include "pipeline/model/transfer.h"

namespace posetransfer::pipeline {
namespace {

// Lengths (B, P, k) of the edges from each point to its neighbours.
at::Tensor EdgeLengths(const at::Tensor& points, const at::Tensor& neighbours) {
  return NeighbourOffsets(points, neighbours).square().sum(-1).clamp_min(1e-12).sqrt();
}

at::Tensor ToWorld(const TrainingBatch& batch, int role, const at::Tensor& canonical) {
  return canonical * batch.scale[role] + batch.center[role];
}

// Re-canonicalises a generated shape (B, N, 3) so the networks see it like any input.
at::Tensor Canonical(const at::Tensor& points) {
  const at::Tensor lo = std::get<0>(points.min(1, true)), hi = std::get<0>(points.max(1, true));
  const at::Tensor scale = std::get<0>((hi - lo).max(-1, true)).detach();
  return (points - 0.5 * (lo + hi).detach()) / scale;
}

// The labelled facing (B, 2) of role r's meshes turned by their jitter
// (TrainingBatch::facing_noise x LossWeights::facing_jitter).
at::Tensor JitteredFacing(const at::Tensor& label, const TrainingBatch& batch, int r,
                          const LossWeights& weights) {
  const at::Tensor jitter = batch.facing_noise[r] * weights.facing_jitter;
  return at::stack({label.select(-1, 0) * jitter.cos() - label.select(-1, 1) * jitter.sin(),
                    label.select(-1, 1) * jitter.cos() + label.select(-1, 0) * jitter.sin()},
                   -1);
}

// Mean squared distance of keypoints (B, K, 3) from role r's labels, over 4 roles.
at::Tensor KeypointError(const at::Tensor& keypoints, const TrainingBatch& batch, int r) {
  return (keypoints - batch.keypoints[r]).square().sum(-1).mean() / 4;
}

// Keypoints (B, K, 3) of canonical `points` (B, N, 3) turned by `facing` (B, 2) as a
// runner reads them, without gradient: the detector in eval mode (the keypoint subsets),
// then PlaceAndRefineKeypoints (the crop refiner only where `dense`, (B, D, 3), is defined).
at::Tensor RunnerKeypoints(PoseTransferNet& net, const at::Tensor& points,
                           const at::Tensor& facing, const at::Tensor& dense) {
  at::NoGradGuard no_grad;
  const EvalModeGuard eval_mode(net);
  MeshAnalysis m = net->Analyze(points, facing, /*encode_points=*/false);
  PlaceAndRefineKeypoints(*net, m, dense);
  return m.keypoints;
}

}  // namespace

at::Tensor GmmPseudoLabels(const KinematicTree& tree, const at::Tensor& points,
                           const at::Tensor& joints, double temperature) {
  const at::Tensor d = BoneDistances(tree, points, joints);  // (B, N, K)
  const at::Tensor nearest = at::one_hot(d.argmin(-1), tree.num_joints()).to(d.scalar_type());
  const at::Tensor radius =
      ((d * nearest).sum(1) / nearest.sum(1).clamp_min(1.0)).clamp_min(0.01).unsqueeze(1);
  return at::softmax(-temperature * d / radius, -1).detach();
}

at::Tensor CenteredSquaredError(const at::Tensor& a, const at::Tensor& b) {
  return ((a - a.mean(1, true)) - (b - b.mean(1, true))).square().mean({1, 2});
}

StepLosses ComputeFacingLosses(PoseTransferNet& net, const TrainingBatch& batch) {
  StepLosses l;
  l.facing = at::zeros({}, batch.points[0].options());
  for (int r = 0; r < 4; ++r) {
    l.facing = l.facing + at::cross_entropy_loss(net->FacingLogits(batch.points[r]),
                                                 FacingBin(FacingFromJoints(net->tree(), batch.keypoints[r]))) /
                              4;
  }
  l.keypoint = l.coarse_keypoint = l.skin = l.cycle = l.self = l.labelled_self = l.edge =
      l.facing_check = l.crop_keypoint = at::zeros_like(l.facing);
  l.total = l.facing;
  return l;
}

StepLosses ComputeCropLosses(PoseTransferNet& net, const TrainingBatch& batch,
                             const LossWeights& weights) {
  StepLosses l;
  l.crop_keypoint = at::zeros({}, batch.points[0].options());
  for (int r = 0; r < 4; ++r) {
    TORCH_CHECK(batch.dense[r].defined(), "the crop phase needs the batch's dense samples");
    const at::Tensor& label = batch.keypoints[r];
    const at::Tensor facing = JitteredFacing(FacingFromJoints(net->tree(), label), batch, r, weights);
    const at::Tensor spread = at::rand({label.size(0), label.size(1), 1}, label.options());
    at::Tensor centres = label + at::randn_like(label) * spread * weights.crop_noise;
    if (weights.crop_detected_share > 0) {
      // Only the meshes drawn are read, as a runner reads them (outside training: the
      // keypoint subsets).
      const at::Tensor rows =
          at::nonzero(at::rand({label.size(0)}, label.options()) < weights.crop_detected_share)
              .flatten();
      if (rows.numel() > 0) {
        centres = centres.index_copy(
            0, rows,
            RunnerKeypoints(net, batch.points[r].index_select(0, rows),
                            facing.index_select(0, rows), /*dense=*/at::Tensor()));
      }
    }
    for (int round = 0; round < weights.crop_rounds; ++round) {
      centres = net->CropRefinedKeypoints(batch.dense[r], centres.detach(), facing);
      l.crop_keypoint = l.crop_keypoint + KeypointError(centres, batch, r) / weights.crop_rounds;
    }
  }
  l.keypoint = l.coarse_keypoint = l.skin = l.cycle = l.self = l.labelled_self = l.edge =
      l.facing = l.facing_check = at::zeros_like(l.crop_keypoint);
  l.total = l.crop_keypoint;
  return l;
}

namespace {

// Analyses the 4 meshes of each quadruple, aligned by their jittered labelled facing,
// skins the sources A (role 0) and D (role 3) into `skin_a`, `skin_d` (B, P, K), and sets
// l.facing, l.keypoint, l.facing_check (means over the roles) and l.skin; the other terms
// are zero. With LossWeights::runner_keypoints the analyses then hold the runner's keypoints
// (and twists read from them), the keypoint terms the detector's.
void AnalyzeLabelled(PoseTransferNet& net, const TrainingBatch& batch, const LossWeights& weights,
                     MeshAnalysis (&analysis)[4], at::Tensor& skin_a, at::Tensor& skin_d,
                     StepLosses& l) {
  const KinematicTree& tree = net->tree();
  l.facing = at::zeros({}, batch.points[0].options());
  l.keypoint = at::zeros_like(l.facing);
  l.coarse_keypoint = at::zeros_like(l.facing);
  l.facing_check = at::zeros_like(l.facing);
  auto error = [&](const at::Tensor& keypoints, int role) {
    return KeypointError(keypoints, batch, role);
  };
  for (int r = 0; r < 4; ++r) {
    const at::Tensor label = FacingFromJoints(tree, batch.keypoints[r]);
    const at::Tensor jittered = JitteredFacing(label, batch, r, weights);
    // Only the sources A and D are skinned and refined: B and C need no point encoding.
    analysis[r] = net->Analyze(batch.points[r], jittered, /*encode_points=*/r == 0 || r == 3);
    l.facing = l.facing + at::cross_entropy_loss(analysis[r].facing_logits, FacingBin(label)) / 4;
    l.keypoint = l.keypoint + error(analysis[r].keypoints, r);
    if (analysis[r].coarse_keypoints.defined()) {
      l.coarse_keypoint = l.coarse_keypoint + error(analysis[r].coarse_keypoints, r);
    }
    if (weights.runner_keypoints) {
      // The runner's values with the detector's gradients; the twist read again from them.
      TORCH_CHECK(!net->options().keypoint_crops || net->keypoint_crop_rounds() == 0 ||
                      batch.dense[r].defined(),
                  "runner_keypoints with a crop refiner needs the batch's dense samples");
      MeshAnalysis& m = analysis[r];
      const at::Tensor read = RunnerKeypoints(net, batch.points[r], jittered, batch.dense[r]);
      m.keypoints = m.keypoints + (read - m.keypoints).detach();
      m.twist = net->Twist(m.twist_global, m.keypoints);
    }
    if (analysis[r].facing_check.defined()) {
      // Turned by its facing, the mesh faces +Z; turned by that plus pi, -Z.
      const at::Tensor& front = analysis[r].facing_check;
      const at::Tensor back = net->FacingCheckLogits(batch.points[r], -jittered);
      l.facing_check = l.facing_check +
                       (at::binary_cross_entropy_with_logits(front, at::ones_like(front)) +
                        at::binary_cross_entropy_with_logits(back, at::zeros_like(back))) /
                           8;
    }
  }
  auto skin_error = [&](int role, at::Tensor& skin) {
    skin = net->Skin(analysis[role]);
    return (skin - GmmPseudoLabels(tree, batch.points[role], batch.keypoints[role],
                                   weights.gmm_temperature))
        .square()
        .mean();
  };
  l.skin = 0.5 * (skin_error(0, skin_a) + skin_error(3, skin_d));
  l.cycle = l.self = l.labelled_self = l.edge = l.crop_keypoint = at::zeros_like(l.facing);
}

}  // namespace

StepLosses ComputeLabelLosses(PoseTransferNet& net, const TrainingBatch& batch,
                              const LossWeights& weights) {
  MeshAnalysis analysis[4];
  at::Tensor skin_a, skin_d;
  StepLosses l;
  AnalyzeLabelled(net, batch, weights, analysis, skin_a, skin_d, l);
  l.total = weights.keypoint * (l.keypoint + l.coarse_keypoint) + weights.skin * l.skin +
            weights.facing * l.facing + weights.facing_check * l.facing_check;
  return l;
}

StepLosses ComputeLosses(PoseTransferNet& net, const TrainingBatch& batch,
                         const LossWeights& weights) {
  enum { A = 0, B = 1, C = 2, D = 3 };
  MeshAnalysis analysis[4];
  StepLosses l;
  at::Tensor weights_a, weights_d;
  AnalyzeLabelled(net, batch, weights, analysis, weights_a, weights_d, l);

  // The weights that skin a source, as a runner's: checked where asked.
  auto skinning = [&](int role, const at::Tensor& skin, const at::Tensor& joints) {
    if (!weights.bone_side_check) return skin;
    TORCH_CHECK(batch.normals[role].defined(), "bone_side_check needs the batch's normals");
    return CheckBoneSides(net->tree(), batch.points[role], batch.normals[role], joints, skin);
  };
  weights_a = skinning(A, weights_a, analysis[A].keypoints);
  weights_d = skinning(D, weights_d, analysis[D].keypoints);
  // Main transfer: identity 1 into identity 2's pose (no truth exists for it).
  const TransferResult main = TransferPose(net, analysis[A], analysis[C], weights_a);
  // Cycle: identity 2 (pose d) into the pose of the result must give back C.
  const MeshAnalysis generated = net->Analyze(Canonical(main.refined), {}, /*encode_points=*/false);
  const TransferResult cycle = TransferPose(net, analysis[D], generated, weights_d);
  // Self: identity 1 into its own other pose must give that pose.
  const TransferResult self = TransferPose(net, analysis[A], analysis[B], weights_a);

  // Per mesh, relative to its own squared extent, then averaged: a sum over the batch, so
  // data-parallel ranks average to the same value.
  l.cycle = (CenteredSquaredError(ToWorld(batch, D, cycle.refined), batch.world[C]) /
             batch.scale[C].square().view({-1}))
                .mean();
  // Per mesh of B, relative to its squared extent, then averaged (as the cycle term).
  auto error_to_b = [&](const at::Tensor& refined) {
    return (CenteredSquaredError(ToWorld(batch, A, refined), batch.world[B]) /
            batch.scale[B].square().view({-1}))
        .mean();
  };
  l.self = error_to_b(self.refined);
  l.labelled_self = at::zeros_like(l.self);
  if (weights.labelled_self > 0) {
    // The same transfer from the labels, twists and A's weights read from them too: no
    // gradient of it reaches the detector or the facing network.
    auto labelled = [&](int role) {
      MeshAnalysis m = analysis[role];
      m.keypoints = batch.keypoints[role];
      m.twist = net->Twist(analysis[role].twist_global.detach(), m.keypoints);
      return m;
    };
    const MeshAnalysis source = labelled(A);
    l.labelled_self = error_to_b(
        TransferPose(net, source, labelled(B), skinning(A, net->Skin(source), source.keypoints))
            .refined);
  }

  const at::Tensor knn_a = NearestNeighbours(batch.points[A], 8);
  const at::Tensor knn_d = NearestNeighbours(batch.points[D], 8);
  const at::Tensor rest_a = EdgeLengths(batch.points[A], knn_a);
  const at::Tensor rest_d = EdgeLengths(batch.points[D], knn_d);
  l.edge = ((EdgeLengths(main.refined, knn_a) - rest_a).square().mean() +
            (EdgeLengths(self.refined, knn_a) - rest_a).square().mean() +
            (EdgeLengths(cycle.refined, knn_d) - rest_d).square().mean()) /
           3;
  l.total = weights.keypoint * (l.keypoint + l.coarse_keypoint) + weights.skin * l.skin +
            weights.cycle * l.cycle +
            weights.self * l.self + weights.labelled_self * l.labelled_self +
            weights.edge * l.edge + weights.facing * l.facing +
            weights.facing_check * l.facing_check;
  return l;
}

}  // namespace posetransfer::pipeline
