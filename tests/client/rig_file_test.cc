#include "client/rig_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "client/response_conversion.h"
#include "pipeline/common/file_io.h"
#include "tests/testing/status_matchers.h"

namespace posetransfer::client {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

RigFile TwoJointRig() {
  RigFile rig;
  rig.joint_names = {"pelvis", "head"};
  rig.joints.resize(2, 3);
  rig.joints << 0.0f, 0.9f, 0.01f, 0.0f, 1.6f, 1.0e-7f;
  rig.weight_names = {"head", "pelvis"};
  rig.weights.resize(3, 2);
  rig.weights << 1, 0, 0.25f, 0.75f, 0.1f, 0.9f;
  return rig;
}

// What analyze --rig_out writes, transfer --source_rig reads back exactly (floats kept to
// the last bit), whatever order the names come in.
TEST(RigFile, RoundTripsJointsAndWeights) {
  const std::string path = ::testing::TempDir() + "/rig_test.json";
  const RigFile rig = TwoJointRig();
  ASSERT_THAT(WriteRigFile(path, rig), testing::IsOk());
  PT_ASSERT_OK_AND_ASSIGN(const RigFile read, ReadRigFile(path));
  // JSON objects come back sorted by name.
  ASSERT_THAT(read.joint_names, ElementsAre("head", "pelvis"));
  EXPECT_EQ(read.joints.row(0), rig.joints.row(1));
  EXPECT_EQ(read.joints.row(1), rig.joints.row(0));
  ASSERT_THAT(read.weight_names, ElementsAre("head", "pelvis"));
  EXPECT_EQ(read.weights, rig.weights);

  // As sent: joints by name, weights dense over their names.
  const v1::Rig proto = RigToProto(read);
  EXPECT_THAT(proto.joints().joint_names(), ElementsAre("head", "pelvis"));
  EXPECT_THAT(proto.joints().positions(), ElementsAre(0.0f, 1.6f, 1.0e-7f, 0.0f, 0.9f, 0.01f));
  EXPECT_EQ(proto.weights().num_vertices(), 3);
  EXPECT_THAT(proto.weights().dense(), ElementsAre(1, 0, 0.25f, 0.75f, 0.1f, 0.9f));

  RigFile joints_only = rig;
  joints_only.weight_names.clear();
  joints_only.weights.resize(0, 0);
  ASSERT_THAT(WriteRigFile(path, joints_only), testing::IsOk());
  PT_ASSERT_OK_AND_ASSIGN(const RigFile joints_read, ReadRigFile(path));
  EXPECT_TRUE(joints_read.weight_names.empty());
  EXPECT_FALSE(RigToProto(joints_read).has_weights());
  RigFile mismatched = rig;
  mismatched.joint_names.pop_back();
  EXPECT_THAT(WriteRigFile(path, mismatched), testing::StatusIs(absl::StatusCode::kInvalidArgument));
}

TEST(RigFile, RefusesWhatIsNotARig) {
  const std::string path = ::testing::TempDir() + "/bad_rig_test.json";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"{", "not JSON"},
      {"[1, 2]", "a JSON object"},
      {"{}", "neither"},
      {R"({"joints": {"pelvis": [0, 1, 2]}, "bones": {}})", "unknown key \"bones\""},
      {R"({"joints": {"pelvis": [0, 1]}})", "joint \"pelvis\" must be [x, y, z]"},
      {R"({"joints": {"pelvis": [0, "1", 2]}})", "joint \"pelvis\" must be [x, y, z]"},
      {R"({"joints": []})", "\"joints\" must be an object"},
      {R"({"weights": {"pelvis": [1, 1], "head": [0]}})", "\"pelvis\" has 2 weights, but \"head\" has 1"},
      {R"({"weights": {"pelvis": []}})", "one weight per vertex"},
      {R"({"weights": {"pelvis": [1, null]}})", "weight 1 of \"pelvis\""},
  };
  for (const auto& [text, says] : cases) {
    ASSERT_THAT(pipeline::WriteFileAtomically(path, text), testing::IsOk());
    const absl::StatusOr<RigFile> rig = ReadRigFile(path);
    EXPECT_THAT(rig, testing::StatusIs(absl::StatusCode::kInvalidArgument)) << text;
    if (!rig.ok()) {
      EXPECT_THAT(rig.status().message(), HasSubstr(says)) << text;
      EXPECT_THAT(rig.status().message(), HasSubstr(path)) << text;
    }
  }
  EXPECT_THAT(ReadRigFile(path + ".missing"), testing::StatusIs(absl::StatusCode::kNotFound));
}

}  // namespace
}  // namespace posetransfer::client
