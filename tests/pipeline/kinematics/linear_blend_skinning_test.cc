#include "pipeline/kinematics/linear_blend_skinning.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include "tests/testing/random_poses.h"

namespace posetransfer::pipeline {
namespace {

using ::posetransfer::testing::MaxAbs;
using ::posetransfer::testing::RandomRotations;

at::Tensor RandomTransforms(int64_t b, int64_t k, at::Generator& gen) {
  return at::cat({RandomRotations({b, k}, at::kDouble, gen),
                  at::randn({b, k, 3, 1}, gen, at::kDouble)},
                 -1);
}

TEST(LinearBlendSkinning, OneHotWeightsApplyOneRigidTransform) {
  at::Generator gen = at::detail::createCPUGenerator(1);
  const int64_t b = 3, n = 100, k = 5;
  const at::Tensor V = at::randn({b, n, 3}, gen, at::kDouble);
  const at::Tensor A = RandomTransforms(b, k, gen);
  const at::Tensor bone = at::randint(0, k, {b, n}, gen, at::kLong);
  const at::Tensor W = at::one_hot(bone, k).to(at::kDouble);
  const at::Tensor out = LinearBlendSkinning(V, W, A);
  for (int64_t i = 0; i < b; ++i) {
    for (int64_t v = 0; v < n; v += 7) {
      const at::Tensor M = A[i][bone[i][v].item<int64_t>()];
      const at::Tensor expected = at::matmul(M.narrow(-1, 0, 3), V[i][v]) + M.select(-1, 3);
      EXPECT_LT(MaxAbs(out[i][v] - expected), 1e-12);
    }
  }
}

TEST(LinearBlendSkinning, BlendsLinearlyAndKeepsRigidMotionsRigid) {
  at::Generator gen = at::detail::createCPUGenerator(2);
  const int64_t b = 2, n = 50, k = 4;
  const at::Tensor V = at::randn({b, n, 3}, gen, at::kDouble);
  const at::Tensor W = at::softmax(at::randn({b, n, k}, gen, at::kDouble), -1);
  // The same transform on every bone moves the mesh rigidly whatever the weights.
  const at::Tensor one = RandomTransforms(b, 1, gen);
  const at::Tensor same = LinearBlendSkinning(V, W, one.expand({b, k, 3, 4}));
  const at::Tensor rigid =
      at::matmul(V, one.select(1, 0).narrow(-1, 0, 3).transpose(-1, -2)) +
      one.select(1, 0).select(-1, 3).unsqueeze(1);
  EXPECT_LT(MaxAbs(same - rigid), 1e-12);
  // Result is the weighted sum of each bone's transformed vertex.
  const at::Tensor A = RandomTransforms(b, k, gen);
  at::Tensor expected = at::zeros_like(V);
  for (int64_t j = 0; j < k; ++j) {
    const at::Tensor moved =
        at::matmul(V, A.select(1, j).narrow(-1, 0, 3).transpose(-1, -2)) +
        A.select(1, j).select(-1, 3).unsqueeze(1);
    expected += W.select(-1, j).unsqueeze(-1) * moved;
  }
  EXPECT_LT(MaxAbs(LinearBlendSkinning(V, W, A) - expected), 1e-12);
}

TEST(LinearBlendSkinning, RefusesMismatchedShapes) {
  const at::Tensor V = at::zeros({1, 4, 3});
  EXPECT_THROW(LinearBlendSkinning(V, at::zeros({1, 5, 2}), at::zeros({1, 2, 3, 4})),
               c10::Error);
  EXPECT_THROW(LinearBlendSkinning(V, at::zeros({1, 4, 2}), at::zeros({1, 3, 3, 4})),
               c10::Error);
}

}  // namespace
}  // namespace posetransfer::pipeline
