// The weakly supervised training signal of DESIGN.md §2 item 6 for one batch of
// quadruples: keypoints, GMM pseudo skinning labels, cycle, self and edge terms.
#ifndef POSETRANSFER_PIPELINE_TRAIN_LOSSES_H_
#define POSETRANSFER_PIPELINE_TRAIN_LOSSES_H_

#include <ATen/core/Tensor.h>

#include "pipeline/model/pose_transfer_net.h"
#include "pipeline/train/training_set.h"

namespace posetransfer::pipeline {

struct LossWeights {
  double keypoint = 2.0;
  double skin = 0.4;
  double cycle = 1.0;
  double self = 1.0;
  /// The self term again with the labelled keypoints of A and B in place of the detected
  /// ones (A's weights skinned from its labels): the skinning, twist and refinement
  /// networks learn the identity's own other pose without the detector's errors, which
  /// the plain self term lets them compensate. 0 (the presets) leaves it out.
  double labelled_self = 0.0;
  double edge = 0.0005;
  /// Cross-entropy of the facing bins against the facing of the labelled keypoints.
  double facing = 0.1;
  /// Standard deviation (radians) of the jitter added to the labelled facing that aligns
  /// the detector's input while training, so it tolerates estimation errors.
  double facing_jitter = 0.25;
  /// Binary cross-entropy of the front/back check (where the net has one) on each mesh
  /// turned by its jittered labelled facing (faces +Z) and by that plus pi (faces -Z).
  /// Only the check's head learns from it.
  double facing_check = 0.01;
  /// Sharpness T of the GMM pseudo labels softmax_k(-T d_ik / r_k).
  double gmm_temperature = 3.0;
  /// The crop phase (ComputeCropLosses) centres each crop on its labelled keypoint plus
  /// Gaussian noise whose standard deviation per axis is drawn per crop from
  /// [0, crop_noise] (canonical units; 0.03 is about 5 cm on a standing humanoid).
  double crop_noise = 0.03;
  /// Share of the crop phase's meshes whose crops are centred on the detector's own
  /// reading instead (Analyze with the jittered labelled facing, then
  /// PlaceJointsFromWeights, as a runner reads a mesh; without gradient): the refiner
  /// learns the errors it will see. 0 (the presets) centres every crop on label + noise.
  double crop_detected_share = 0.0;
  /// Rounds of the refiner per crop in the crop phase, each from the last one's keypoints
  /// (detached) as a runner's rounds are; the loss is their mean. 1 in the presets.
  int crop_rounds = 1;
  /// In the label and whole-model phases the skinning, twist and refinement networks read
  /// each mesh's keypoints as a runner reads them (eval mode, so the keypoint subsets;
  /// joint placement; the crop refiner's rounds where the net has one, on the batch's dense
  /// samples), not the detector's raw output in training mode. The values are the
  /// runner's and the gradients the detector's (straight through); the keypoint term
  /// still reads the detector's own output. Off in the presets.
  bool runner_keypoints = false;
  /// In the whole-model phase the weights that skin the sources (A, D, and A from its
  /// labels) pass the runner's bone-side check first (CheckBoneSides on
  /// TrainingBatch::normals, which must be defined), so the refiner learns from the coarse
  /// meshes a runner makes and the skinning network is not pulled towards the weights
  /// the check drops. The skin term still reads the network's own weights. Off in the
  /// presets.
  bool bone_side_check = false;
};

struct StepLosses {
  at::Tensor total, keypoint, skin, cycle, self, edge, facing;
  /// The self term with labelled keypoints (zero where LossWeights::labelled_self is 0).
  at::Tensor labelled_self;
  /// The front/back check's cross-entropy (zero without a check).
  at::Tensor facing_check;
  /// The first detector stage's keypoint error, where the net refines its keypoints (else
  /// zero); it joins `keypoint` in `total` with the same weight (deep supervision).
  at::Tensor coarse_keypoint;
  /// The crop refiner's keypoint error (ComputeCropLosses; zero elsewhere).
  at::Tensor crop_keypoint;
};

/// GMM pseudo skinning labels (B, N, K) for points (B, N, 3) and labelled joints
/// (B, K, 3): w_ik = softmax_k(-T d_ik / r_k), d_ik the distance to bone k's segment and
/// r_k that bone's radius, the mean distance of the points nearest to it. Rows sum to 1.
at::Tensor GmmPseudoLabels(const KinematicTree& tree, const at::Tensor& points,
                           const at::Tensor& joints, double temperature);

/// Mean squared difference (B,) of two point sets (B, N, 3) in corresponding order after
/// each is centred on its centroid (a smooth PMD per mesh).
at::Tensor CenteredSquaredError(const at::Tensor& a, const at::Tensor& b);

/// Runs the three transfers (main F(A, C), cycle F(D, F(A, C)) ~ C, self F(A, B) ~ B;
/// and F(A, B) ~ B from the labelled keypoints where weights.labelled_self > 0) and
/// combines the losses. Only labels and same-identity meshes are compared.
StepLosses ComputeLosses(PoseTransferNet& net, const TrainingBatch& batch,
                         const LossWeights& weights);

/// The label phase: the `keypoint`, `skin`, `facing` and `facing_check` terms of
/// ComputeLosses (the detector aligned by the jittered labelled facing); no transfer is
/// run, the cycle, self, labelled self and edge terms are zero.
StepLosses ComputeLabelLosses(PoseTransferNet& net, const TrainingBatch& batch,
                              const LossWeights& weights);

/// The crop phase: `crop_keypoint`, the mean squared error of the crop refiner's keypoints
/// (PoseTransferNetImpl::CropRefinedKeypoints on TrainingBatch::dense, which must be
/// defined) from the labels, each crop centred on its label plus noise
/// (LossWeights::crop_noise; at::randn, so at::manual_seed makes it repeatable) or, for a
/// LossWeights::crop_detected_share of the meshes, on the detector's placed keypoints, the
/// meshes turned by their jittered labelled facing; LossWeights::crop_rounds rounds, their
/// errors averaged; `total` = `crop_keypoint`, the other terms zero. Only the crop refiner
/// gets gradients.
StepLosses ComputeCropLosses(PoseTransferNet& net, const TrainingBatch& batch,
                             const LossWeights& weights);

/// The facing warm-up: only `facing` (the mean cross-entropy of FacingLogits over the
/// 4 x B meshes of the batch) and `total` = `facing`; the other terms are zero.
StepLosses ComputeFacingLosses(PoseTransferNet& net, const TrainingBatch& batch);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_TRAIN_LOSSES_H_
