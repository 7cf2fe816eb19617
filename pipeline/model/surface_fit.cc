#include "pipeline/model/surface_fit.h"

#include <cmath>
#include <vector>

#include <ATen/ATen.h>
#include <torch/optim/adam.h>

#include "absl/strings/str_cat.h"
#include "pipeline/kinematics/forward_kinematics.h"
#include "pipeline/kinematics/inverse_kinematics.h"
#include "pipeline/kinematics/linear_blend_skinning.h"
#include "pipeline/kinematics/rotation.h"

namespace posetransfer::pipeline {
namespace {

// Rows of points (1, N, 3) at `index` (1, M): (1, M, 3).
at::Tensor Gather(const at::Tensor& points, const at::Tensor& index) {
  return points.gather(1, index.unsqueeze(-1).expand({-1, -1, 3}));
}

}  // namespace

absl::Status SurfaceFitOptions::Validate() const {
  if (steps < 0 || steps > kMaxSurfaceFitSteps) {
    return absl::InvalidArgumentError(absl::StrCat("surface fit steps ", steps,
                                                   ": give 0 (no fit) to ", kMaxSurfaceFitSteps));
  }
  if (!(learning_rate > 0.0) || !std::isfinite(learning_rate) || !(keypoint_weight > 0.0) ||
      !std::isfinite(keypoint_weight) || points < 1) {
    return absl::InvalidArgumentError(
        "surface fit: the learning rate, keypoint weight and points must be positive");
  }
  return absl::OkStatus();
}

at::Tensor FitTargetKeypoints(const KinematicTree& tree, const MeshAnalysis& source,
                              const at::Tensor& source_weights, const MeshAnalysis& target,
                              const InverseKinematicsOptions& ik_options,
                              const SurfaceFitOptions& options) {
  const at::Tensor detected = target.keypoints.detach();
  if (options.steps <= 0) return detected;
  at::AutoGradMode grad(true);
  const int64_t count = options.points;
  // The source's points and weights thinned alike.
  const at::Tensor points_and_weights = EvenlySpaced(
      at::cat({source.points.detach(), source_weights.detach().to(source.points.dtype())}, -1),
      count);
  const at::Tensor V = points_and_weights.narrow(-1, 0, 3);
  const at::Tensor W = points_and_weights.narrow(-1, 3, points_and_weights.size(-1) - 3);
  const at::Tensor ks = source.keypoints.detach();
  const at::Tensor twist = source.twist.defined() && target.twist.defined()
                               ? RelativeTwist(source.twist, target.twist).detach()
                               : at::Tensor();
  const at::Tensor scale =
      (SummedBoneLength(tree, detected) / SummedBoneLength(tree, ks).clamp_min(1e-12))
          .view({-1, 1, 1});
  const at::Tensor surface =
      EvenlySpaced(target.points.detach(), count) - detected.narrow(1, 0, 1);
  at::Tensor keypoints = detected.clone().requires_grad_(true);
  at::Tensor shift = at::zeros({1, 1, 3}, detected.options()).requires_grad_(true);
  torch::optim::Adam adam(std::vector<at::Tensor>{keypoints, shift},
                          torch::optim::AdamOptions(options.learning_rate));
  for (int step = 0; step < options.steps; ++step) {
    adam.zero_grad();
    const JointRotations ik =
        InverseKinematics(tree, ks, keypoints, twist, ik_options);
    const at::Tensor joints = ForwardKinematics(tree, ks, ik.global);
    const at::Tensor posed = LinearBlendSkinning(V, W, BoneTransforms(ks, ik.global, joints));
    const at::Tensor x = (posed - joints.narrow(1, 0, 1)) * scale + shift;
    // Nearest neighbours are found without gradients; the distances to them carry them.
    at::Tensor to_surface, to_posed;
    {
      at::NoGradGuard no_grad;
      const at::Tensor d = at::cdist(x, surface);
      to_surface = d.argmin(2);
      to_posed = d.argmin(1);
    }
    const at::Tensor overlay = 0.5 * ((x - Gather(surface, to_surface)).norm(2, -1).mean() +
                                      (surface - Gather(x, to_posed)).norm(2, -1).mean());
    const at::Tensor loss =
        overlay + options.keypoint_weight * (keypoints - detected).square().sum(-1).mean();
    loss.backward();
    adam.step();
  }
  return keypoints.detach();
}

}  // namespace posetransfer::pipeline
