#include "client/response_conversion.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/testing/status_matchers.h"

namespace posetransfer::client {
namespace {

TEST(DenseWeights, SparseTopKBecomesARowPerVertex) {
  v1::SkinningWeights w;
  for (const char* name : {"a", "b", "c"}) w.add_joint_names(name);
  w.set_num_vertices(2);
  w.set_top_k(2);
  for (uint32_t j : {2u, 0u, 1u, 2u}) w.add_joints(j);
  for (float x : {0.75f, 0.25f, 0.5f, 0.5f}) w.add_weights(x);
  PT_ASSERT_OK_AND_ASSIGN(const pipeline::AttributeValues W, DenseWeights(w));
  pipeline::AttributeValues expected(2, 3);
  expected << 0.25f, 0, 0.75f, 0, 0.5f, 0.5f;
  EXPECT_EQ(W, expected);

  w.set_joints(0, 3);  // out of range
  EXPECT_THAT(DenseWeights(w).status(), testing::StatusIs(absl::StatusCode::kInvalidArgument));
  w.clear_weights();
  EXPECT_THAT(DenseWeights(w).status(), testing::StatusIs(absl::StatusCode::kInvalidArgument));
}

TEST(RigFromResponse, NeedsMatchingSkeletonAndWeights) {
  v1::Keypoints k;
  for (const char* name : {"root", "tip"}) k.add_joint_names(name);
  for (float x : {0.f, 0.f, 0.f, 0.f, 1.f, 0.f}) k.add_positions(x);
  k.add_parents(-1);
  k.add_parents(0);
  v1::SkinningWeights w;
  w.add_joint_names("root");
  w.add_joint_names("tip");
  w.set_num_vertices(1);
  w.add_dense(0.5f);
  w.add_dense(0.5f);
  PT_ASSERT_OK_AND_ASSIGN(const pipeline::GltfRig rig, RigFromResponse(k, w));
  EXPECT_EQ(rig.parents, (std::vector<int>{-1, 0}));
  EXPECT_FLOAT_EQ(rig.joints(1, 1), 1.f);
  k.clear_parents();
  EXPECT_THAT(RigFromResponse(k, w).status(), testing::StatusIs(absl::StatusCode::kInvalidArgument));
}

}  // namespace
}  // namespace posetransfer::client
