#include "pipeline/model/bone_side_check.h"

#include <ATen/ATen.h>

#include "pipeline/model/pose_transfer_net.h"

namespace posetransfer::pipeline {

namespace {

// 0 below `centre` - `half`, 1 above `centre` + `half`, linear between.
at::Tensor Ramp(const at::Tensor& x, double centre, double half) {
  return ((x - (centre - half)) / (2 * half)).clamp(0.0, 1.0);
}

}  // namespace

at::Tensor CheckBoneSides(const KinematicTree& tree, const at::Tensor& points,
                          const at::Tensor& normals, const at::Tensor& joints,
                          const at::Tensor& weights) {
  const at::Tensor offsets = BoneOffsets(tree, points, joints);       // (B, N, K, 3)
  const at::Tensor beyond = -(offsets * normals.unsqueeze(2)).sum(-1);  // (B, N, K)
  const at::Tensor cosine = beyond / offsets.norm(2, -1).clamp_min(1e-12);
  // Each threshold's ramp keeps the result continuous in the mesh and the keypoints.
  const at::Tensor outside = Ramp(cosine, kBoneSideCosine, kBoneSideRamp) *
                             Ramp(beyond, kBoneSideDistance, kBoneSideDistanceRamp);
  const at::Tensor kept = weights * (1.0 - outside);
  const at::Tensor mass = kept.sum(-1, /*keepdim=*/true);
  const at::Tensor trust = Ramp(mass, kBoneSideMinKept, kBoneSideRamp);
  return trust * (kept / mass.clamp_min(1e-12)) + (1.0 - trust) * weights;
}

}  // namespace posetransfer::pipeline
