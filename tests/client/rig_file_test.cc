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

// A game rig's skin: a root, a spine, a hand with a finger below it, and a helper bone
// outside the hierarchy that no vertex follows.
pipeline::GltfRig GameSkin() {
  pipeline::GltfRig skin;
  skin.joint_names = {"Hips", "Spine", "LeftHand", "LeftHandIndex1", "Helper"};
  skin.parents = {-1, 0, 1, 2, -1};
  skin.joints.resize(5, 3);
  skin.joints << 0, 1, 0, 0, 1.2f, 0, 0.6f, 1.4f, 0, 0.7f, 1.4f, 0, 5, 5, 5;
  skin.weights = pipeline::AttributeValues::Zero(3, 5);
  skin.weights.row(0) << 1, 0, 0, 0, 0;
  skin.weights.row(1) << 0, 0.5f, 0.5f, 0, 0;
  skin.weights.row(2) << 0, 0, 0.25f, 0.75f, 0;
  return skin;
}

// The bones a joint map names become the model's joints; an unnamed bone's weights go to
// its nearest named ancestor; without a map every bone is a joint of its own name.
TEST(RigFile, SkinBonesAreRenamedAndUnnamedOnesFoldIntoTheirAncestors) {
  const pipeline::GltfRig skin = GameSkin();
  const JointMap map = {{"Hips", "pelvis"}, {"Spine", "spine1"}, {"LeftHand", "left_wrist"}};
  PT_ASSERT_OK_AND_ASSIGN(const RigFile rig, RigFileFromSkin(skin, &map));
  ASSERT_THAT(rig.joint_names, ElementsAre("pelvis", "spine1", "left_wrist"));
  EXPECT_EQ(rig.weight_names, rig.joint_names);
  EXPECT_EQ(rig.joints.row(2), skin.joints.row(2));
  ASSERT_EQ(rig.weights.rows(), 3);
  EXPECT_THAT(std::vector<float>(rig.weights.data(), rig.weights.data() + 9),
              ElementsAre(1, 0, 0, 0, 0.5f, 0.5f, 0, 0, 1));  // the finger's 0.75 on the hand

  PT_ASSERT_OK_AND_ASSIGN(const RigFile same, RigFileFromSkin(skin, nullptr));
  EXPECT_EQ(same.joint_names, skin.joint_names);
  EXPECT_EQ(same.weights, skin.weights);

  pipeline::GltfRig stray = skin;
  stray.weights.row(0) << 0.5f, 0, 0, 0, 0.5f;  // the helper bone now holds weight
  EXPECT_THAT(RigFileFromSkin(stray, &map),
              testing::StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("\"Helper\"")));
  const JointMap none = {{"Tail", "tail1"}};
  EXPECT_THAT(RigFileFromSkin(skin, &none),
              testing::StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("none of the skin's bones")));
}

TEST(RigFile, JointMapsNameEachJointOnce) {
  const std::string path = ::testing::TempDir() + "/joint_map_test.json";
  ASSERT_THAT(pipeline::WriteFileAtomically(path, R"({"Hips": "pelvis", "Spine": "spine1"})"),
              testing::IsOk());
  PT_ASSERT_OK_AND_ASSIGN(const JointMap map, ReadJointMap(path));
  EXPECT_EQ(map, (JointMap{{"Hips", "pelvis"}, {"Spine", "spine1"}}));
  for (const auto& [text, says] : std::vector<std::pair<std::string, std::string>>{
           {R"({"Hips": "pelvis", "Root": "pelvis"})", "given to two bones"},
           {R"({"Hips": 3})", "must map to a joint name"},
           {"[]", "a joint map is a JSON object"}}) {
    ASSERT_THAT(pipeline::WriteFileAtomically(path, text), testing::IsOk());
    EXPECT_THAT(ReadJointMap(path), testing::StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(says)))
        << text;
  }
  // A joint map is for glTF skins; a rig file already names the model's joints.
  EXPECT_THAT(ReadRig(path, path), testing::StatusIs(absl::StatusCode::kInvalidArgument,
                                                     HasSubstr("renames a glTF file's bones")));
}

}  // namespace
}  // namespace posetransfer::client
