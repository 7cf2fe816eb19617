#ifndef POSETRANSFER_PIPELINE_KINEMATICS_LINEAR_BLEND_SKINNING_H_
#define POSETRANSFER_PIPELINE_KINEMATICS_LINEAR_BLEND_SKINNING_H_

#include <ATen/core/Tensor.h>

namespace posetransfer::pipeline {

/// Linear blend skinning (DESIGN.md §2 item 4): v'_i = (sum_k w_ik A_k) [v_i; 1].
/// `V` (B, N, 3) source vertices, `W` (B, N, K) skinning weights (rows normally sum to 1;
/// not renormalised here), `A` (B, K, 3, 4) bone transforms from BoneTransforms.
/// Returns (B, N, 3) in the posed frame. Throws c10::Error on mismatched shapes.
at::Tensor LinearBlendSkinning(const at::Tensor& V, const at::Tensor& W, const at::Tensor& A);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_KINEMATICS_LINEAR_BLEND_SKINNING_H_
