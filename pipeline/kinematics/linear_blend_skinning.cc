#include "pipeline/kinematics/linear_blend_skinning.h"

#include <ATen/ATen.h>

namespace posetransfer::pipeline {

at::Tensor LinearBlendSkinning(const at::Tensor& V, const at::Tensor& W, const at::Tensor& A) {
  TORCH_CHECK(V.dim() == 3 && V.size(2) == 3, "vertices must be (B, N, 3), got ", V.sizes());
  TORCH_CHECK(W.dim() == 3 && W.size(0) == V.size(0) && W.size(1) == V.size(1),
              "weights must be (B, N, K) with B, N of the vertices ", V.sizes(), ", got ",
              W.sizes());
  TORCH_CHECK(A.dim() == 4 && A.size(0) == V.size(0) && A.size(1) == W.size(2) &&
                  A.size(2) == 3 && A.size(3) == 4,
              "bone transforms must be (B, K, 3, 4) with K of the weights, got ", A.sizes());
  // Blend the 12 matrix entries first: (B, N, K) x (B, K, 12) -> (B, N, 3, 4).
  const at::Tensor M = at::bmm(W, A.flatten(2)).unflatten(-1, {3, 4});
  const at::Tensor rotated =
      at::matmul(M.narrow(-1, 0, 3), V.unsqueeze(-1)).squeeze(-1);
  return rotated + M.select(-1, 3);
}

}  // namespace posetransfer::pipeline
