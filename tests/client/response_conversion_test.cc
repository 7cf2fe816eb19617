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

v1::Facing MakeFacing(v1::Facing::Origin origin, float probability, float opposite) {
  v1::Facing f;
  f.set_origin(origin);
  for (float c : {1.0f, 0.0f, 0.0f}) f.add_forward(c);
  f.set_probability(probability);
  f.set_opposite_probability(opposite);
  return f;
}

TEST(FacingWarning, OnlyAnEstimateWhoseOppositeIsPlausibleWarns) {
  // A given axis, a sure estimate, and one whose opposite holds under a tenth: no warning.
  const auto warning = [](const v1::Facing& f) {
    return FacingWarning(f, "the target", "--target_forward");
  };
  EXPECT_EQ(warning(MakeFacing(v1::Facing::ORIGIN_GIVEN, 1.0f, 0.0f)), "");
  EXPECT_EQ(warning(MakeFacing(v1::Facing::ORIGIN_ESTIMATED, 0.95f, 0.01f)), "");
  EXPECT_EQ(warning(MakeFacing(v1::Facing::ORIGIN_ESTIMATED, 0.5f, 0.045f)), "");
  // An estimate a half turn may be off names the mesh, the numbers and the way out; so
  // does one the votes turned round (its opposite the likelier for the facing network).
  const std::string w = warning(MakeFacing(v1::Facing::ORIGIN_ESTIMATED, 0.78f, 0.18f));
  EXPECT_THAT(w, ::testing::HasSubstr("the target may face the other way"));
  EXPECT_THAT(w, ::testing::HasSubstr("(1.00, 0.00, 0.00) at probability 0.78, the opposite at 0.18"));
  EXPECT_THAT(w, ::testing::HasSubstr("with --target_forward"));
  EXPECT_NE(warning(MakeFacing(v1::Facing::ORIGIN_ESTIMATED, 0.03f, 0.9f)), "");
  // A malformed answer (no vector) is not worth a warning.
  v1::Facing empty = MakeFacing(v1::Facing::ORIGIN_ESTIMATED, 0.5f, 0.5f);
  empty.clear_forward();
  EXPECT_EQ(warning(empty), "");
}

}  // namespace
}  // namespace posetransfer::client
