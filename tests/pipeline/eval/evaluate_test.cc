#include "pipeline/eval/evaluate.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "pipeline/common/status_macros.h"
#include "pipeline/skeleton/standard_trees.h"
#include "pipeline/synth/dataset_writer.h"
#include "tests/testing/status_matchers.h"

namespace posetransfer::pipeline {
namespace {

using ::posetransfer::testing::StatusIs;

TEST(EvaluateMetrics, KeypointAndWeightErrors) {
  Keypoints a(2, 3), b(2, 3);
  a << 0, 0, 0, 1, 0, 0;
  b << 5, 5, 5, 6, 5, 5;  // a translated copy
  EXPECT_NEAR(KeypointErrorMm(a, b), 0.0, 1e-12);
  b(1, 0) = 6.002;  // each centred point moves 1 mm
  EXPECT_NEAR(KeypointErrorMm(a, b), 1.0, 1e-9);
  b(1, 0) = 6.004;  // and now 2 mm each
  const Eigen::VectorXd per_joint = KeypointErrorsMm(a, b);
  ASSERT_EQ(per_joint.size(), 2);
  EXPECT_NEAR(per_joint[0], 2.0, 1e-9);
  EXPECT_NEAR(per_joint[1], 2.0, 1e-9);
  AttributeValues w(2, 2), v(2, 2);
  w << 1, 0, 0.5, 0.5;
  v << 0, 1, 0.5, 0.5;
  EXPECT_NEAR(SkinningWeightError(w, v), 0.5, 1e-7);
}

// Humanoids face across their hips (left_hip - right_hip) x Y, quadrupeds along the spine
// from the pelvis; both on the floor, unit length.
TEST(EvaluateMetrics, LabelledForwardIsTheLabelsFacing) {
  const KinematicTree& humanoid = Humanoid24Tree();
  Keypoints joints = Keypoints::Zero(humanoid.num_joints(), 3);
  joints.row(*humanoid.JointIndex("left_hip")) << 0.1f, 0.9f, 0.0f;  // the left at +X
  joints.row(*humanoid.JointIndex("right_hip")) << -0.1f, 0.95f, 0.0f;
  EXPECT_TRUE(LabelledForward(humanoid, joints).isApprox(Eigen::Vector3d::UnitZ(), 1e-6));
  joints.row(*humanoid.JointIndex("left_hip")) << 0.0f, 0.9f, -0.1f;  // a quarter turn
  joints.row(*humanoid.JointIndex("right_hip")) << 0.0f, 0.9f, 0.1f;
  EXPECT_TRUE(LabelledForward(humanoid, joints).isApprox(Eigen::Vector3d::UnitX(), 1e-6));
  const KinematicTree& quadruped = Quadruped26Tree();
  Keypoints spine = Keypoints::Zero(quadruped.num_joints(), 3);
  spine.row(*quadruped.JointIndex("spine1")) << 0.0f, 0.2f, -0.3f;
  EXPECT_TRUE(LabelledForward(quadruped, spine).isApprox(-Eigen::Vector3d::UnitZ(), 1e-6));
  EXPECT_TRUE(LabelledForward(quadruped, Keypoints::Zero(quadruped.num_joints(), 3)).isZero());
}

// A small generated data set end to end: the layout the writer documents, the oracle
// exact up to the posed-source floor, the source baseline far worse.
TEST(Evaluate, SmallDatasetScoresSourceAndOracle) {
  const std::string root =
      (std::filesystem::temp_directory_path() / ("pt_synth_" + std::to_string(::getpid())))
          .string();
  synth::DatasetOptions options;
  options.train_humanoids = options.train_quadrupeds = 1;
  options.test_humanoids = options.test_quadrupeds = 2;
  options.train_poses = 2;
  options.humanoid_pairs = options.quadruped_pairs = options.cross_resolution_pairs = 3;
  ASSERT_TRUE(synth::GenerateDataset(options, root, nullptr).ok());
  for (const char* file : {"dataset.json", "identities/h_train_000.json",
                           "identities/q_test_001_test.drc", "train/h_train_000/0001.drc",
                           "train/q_train_000/0001.json", "test/cross_resolution.json",
                           "test/humanoid/002_gt.drc"}) {
    EXPECT_TRUE(std::filesystem::exists(root + "/" + file)) << file;
  }
  const auto source = BuiltinMethod("source");
  const auto oracle = BuiltinMethod("oracle");
  ASSERT_TRUE(source.ok() && oracle.ok());
  for (const char* list : {"humanoid", "quadruped", "cross_resolution"}) {
    auto s = EvaluateList(root, list, *source);
    auto o = EvaluateList(root, list, *oracle);
    ASSERT_TRUE(s.ok() && o.ok());
    EXPECT_EQ(s->pairs.size(), 3u);
    EXPECT_EQ(s->failures + o->failures, 0);
    EXPECT_LT(o->pmd * 50, s->pmd) << list;
    ASSERT_TRUE(o->keypoint_mm.has_value());
    EXPECT_LT(*o->keypoint_mm, 1e-3);  // the skeleton itself is exact
    // Per joint, named in the tree's order; every pair has all joints, so the joints'
    // mean is the pairs' mean.
    const std::vector<std::string> joints =
        *list == 'q' ? Quadruped26Tree().joint_names() : Humanoid24Tree().joint_names();
    ASSERT_EQ(s->keypoint_mm_by_joint.size(), joints.size()) << list;
    double mean = 0;
    for (size_t j = 0; j < joints.size(); ++j) {
      EXPECT_EQ(s->keypoint_mm_by_joint[j].first, joints[j]);
      EXPECT_LT(o->keypoint_mm_by_joint[j].second, 1e-3);
      mean += s->keypoint_mm_by_joint[j].second / joints.size();
    }
    EXPECT_GT(mean, 1.0) << list;  // the source's skeleton is another pose's
    EXPECT_NEAR(mean, *s->keypoint_mm, 1e-9) << list;
    EXPECT_NEAR(*o->weight_error, 0.0, 1e-9);
  }
  // A list of both skeletons scores its pairs but reports no joint of either.
  {
    std::ifstream humanoid(root + "/test/humanoid.json"), quadruped(root + "/test/quadruped.json");
    nlohmann::json mixed = nlohmann::json::parse(humanoid);
    const nlohmann::json quadruped_list = nlohmann::json::parse(quadruped);
    for (const nlohmann::json& pair : quadruped_list.at("pairs")) {
      mixed["pairs"].push_back(pair);
    }
    mixed["name"] = "mixed";
    std::ofstream(root + "/test/mixed.json") << mixed.dump();
    auto m = EvaluateList(root, "mixed", *source);
    ASSERT_TRUE(m.ok()) << m.status();
    EXPECT_EQ(m->scored, 6);
    EXPECT_TRUE(m->keypoint_mm.has_value());
    EXPECT_TRUE(m->keypoint_mm_by_joint.empty());
  }
  // Facings: a method that reads each source as its labels face and each target a half
  // turn round has every pair turned, at 0 and 180 degrees; without facings, none counted.
  {
    const TransferMethod turned = [&](const PairInputs& in) -> absl::StatusOr<TransferOutput> {
      PT_ASSIGN_OR_RETURN(TransferOutput out, (*source)(in));
      out.source_forward = LabelledForward(*in.tree, in.source_labels.keypoints);
      out.target_forward = -LabelledForward(*in.tree, in.target_labels.keypoints);
      return out;
    };
    for (const char* list : {"humanoid", "quadruped"}) {
      auto t = EvaluateList(root, list, turned);
      ASSERT_TRUE(t.ok()) << t.status();
      EXPECT_EQ(t->facing_pairs, 3) << list;
      EXPECT_EQ(t->facing_turned, 3) << list;
      for (const PairScore& p : t->pairs) {
        ASSERT_TRUE(p.source_facing_deg && p.target_facing_deg) << list;
        EXPECT_NEAR(*p.source_facing_deg, 0.0, 1e-3) << list;
        EXPECT_NEAR(*p.target_facing_deg, 180.0, 1e-3) << list;
      }
      auto s = EvaluateList(root, list, *source);
      EXPECT_EQ(s->facing_pairs, 0) << list;
      EXPECT_FALSE(s->pairs[0].source_facing_deg.has_value()) << list;
    }
  }
  EXPECT_THAT(EvaluateList(root, "missing", *source), StatusIs(absl::StatusCode::kNotFound));
  EXPECT_THAT(BuiltinMethod("magic"), StatusIs(absl::StatusCode::kNotFound));
  std::filesystem::remove_all(root);
}

}  // namespace
}  // namespace posetransfer::pipeline
