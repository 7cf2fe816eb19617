#include "pipeline/model/bone_side_check.h"

#include <ATen/ATen.h>

#include "pipeline/model/pose_transfer_net.h"

namespace posetransfer::pipeline {

at::Tensor CheckBoneSides(const KinematicTree& tree, const at::Tensor& points,
                          const at::Tensor& normals, const at::Tensor& joints,
                          const at::Tensor& weights) {
  const at::Tensor offsets = BoneOffsets(tree, points, joints);         // (B, N, K, 3)
  const at::Tensor along = (offsets * normals.unsqueeze(2)).sum(-1);    // (B, N, K)
  const at::Tensor length = offsets.norm(2, -1).clamp_min(1e-12);
  const at::Tensor outside =
      at::logical_and(along < -kBoneSideCosine * length, along < -kBoneSideDistance);
  const at::Tensor kept = weights.masked_fill(outside, 0.0);
  const at::Tensor mass = kept.sum(-1, /*keepdim=*/true);
  return at::where(mass >= kBoneSideMinKept, kept / mass.clamp_min(1e-12), weights);
}

}  // namespace posetransfer::pipeline
