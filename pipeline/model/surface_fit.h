// The surface fit: a test-time refinement of a target's detected keypoints, so that the
// source posed by them overlays the target's surface. The keypoint detector underfits,
// most on characters unlike the generator's; the target's own surface says where its
// limbs are.
#ifndef POSETRANSFER_PIPELINE_MODEL_SURFACE_FIT_H_
#define POSETRANSFER_PIPELINE_MODEL_SURFACE_FIT_H_

#include <ATen/core/Tensor.h>

#include "absl/status/status.h"
#include "pipeline/kinematics/inverse_kinematics.h"
#include "pipeline/model/pose_transfer_net.h"

namespace posetransfer::pipeline {

struct SurfaceFitOptions {
  /// Adam steps; 0 leaves the keypoints as detected.
  int steps = 0;
  /// Adam's step size, in canonical units (the mesh's largest side is 1).
  double learning_rate = 0.003;
  /// Weight of the mean squared distance (canonical units) of the keypoints from the
  /// detected ones, against the overlay distance (mean, canonical units).
  double keypoint_weight = 10.0;
  /// Points of each mesh the overlay reads (evenly spaced in input order).
  int points = 512;

  /// InvalidArgument unless 0 <= steps <= kMaxSurfaceFitSteps and the rest are positive
  /// and finite.
  absl::Status Validate() const;
};

/// The most steps a request may ask for (about 9 ms each here).
inline constexpr int kMaxSurfaceFitSteps = 200;

/// Keypoints (1, K, 3; the target's canonical frame), starting from target.keypoints, that
/// minimise the symmetric mean nearest-neighbour distance between the source posed by
/// them (IK with the analyses' twists, FK, LBS of `source.points` (1, N, 3) with
/// `source_weights` (1, N, K)) and `target.points` (1, M, 3), with the root joints on
/// each other and the posed source scaled by the ratio of the two skeletons' summed bone
/// lengths, plus options.keypoint_weight x their mean squared distance from the detected
/// keypoints. The posed source may also shift as a whole. The IK runs with `ik_options`
/// (e.g. {keep_source_orientation, net->twist_references()}). Needs no gradient mode (it
/// turns gradients on itself); returns a tensor without a graph. Throws c10::Error on bad
/// shapes.
at::Tensor FitTargetKeypoints(const KinematicTree& tree, const MeshAnalysis& source,
                              const at::Tensor& source_weights, const MeshAnalysis& target,
                              const InverseKinematicsOptions& ik_options,
                              const SurfaceFitOptions& options);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_MODEL_SURFACE_FIT_H_
