// posetransfer-zeroad end to end on small hand-made 0 A.D. files: triplets whose truth is
// the source character in the target's frame, training identities with keypoints, and
// the exit codes for bad input.
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>

#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "pipeline/codec/mesh_file.h"
#include "pipeline/codec/obj_io.h"
#include "pipeline/common/file_io.h"
#include "pipeline/data/mesh_record.h"
#include "pipeline/data/zero_ad_character.h"
#include "tests/testing/status_matchers.h"
#include "tests/testing/temp_paths.h"
#include "tests/testing/zero_ad_files.h"

namespace posetransfer {
namespace {

using pipeline::BoneState;
using pipeline::ZeroAdModel;

// Runs the tool with `args`; its exit code.
int Zeroad(const std::string& args) {
  const int status = std::system(
      absl::StrCat(POSETRANSFER_ZEROAD_BINARY, " ", args, " > /dev/null 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

void Write(const std::string& path, const std::string& bytes) {
  ASSERT_TRUE(pipeline::WriteFileAtomically(path, bytes).ok()) << path;
}

// The biped with a "head" prop point on the head bone (16).
ZeroAdModel Body(float width) {
  ZeroAdModel body = testing::BipedModel();
  body.mesh.V.col(0) *= width;
  pipeline::PropPoint head;
  head.name = "head";
  head.bone = 16;
  body.prop_points.push_back(head);
  return body;
}

// Bind pose with bone `bone` turned by `degrees` about +X.
std::vector<BoneState> Turned(int bone, float degrees) {
  std::vector<BoneState> pose = testing::BipedModel().bind_states;
  pose[bone].rotation =
      Eigen::Quaternionf(Eigen::AngleAxisf(degrees * M_PI / 180, Eigen::Vector3f::UnitX()));
  return pose;
}

class ZeroadTool : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::TestTempPath("zeroad");
    std::filesystem::create_directories(dir_ + "/clips/walk");
    Write(dir_ + "/a.pmd", testing::PmdBytes(Body(1.0f)));
    Write(dir_ + "/b.pmd", testing::PmdBytes(Body(1.3f)));
    ZeroAdModel hat;
    hat.mesh.V.resize(3, 3);
    hat.mesh.V << 0, 0, 0, 0.1f, 0, 0, 0, 0.1f, 0.1f;
    hat.mesh.F.resize(1, 3);
    hat.mesh.F << 0, 1, 2;
    Write(dir_ + "/hat.pmd", testing::PmdBytes(hat));
    Write(dir_ + "/characters.txt", "# name body props\na a.pmd head=hat.pmd\nb b.pmd\n");
    pipeline::ZeroAdAnimation idle, walk;
    idle.num_bones = walk.num_bones = 46;
    idle.frames = {Turned(3, 10), Turned(3, 40)};
    walk.frames = {Turned(32, 30), Turned(30, -20), Turned(0, 90)};
    Write(dir_ + "/clips/idle.psa", testing::PsaBytes(idle));
    Write(dir_ + "/clips/walk/walk.psa", testing::PsaBytes(walk));
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string dir_;
};

TEST_F(ZeroadTool, TripletsHoldTheSourceInTheTargetsFrame) {
  ASSERT_EQ(Zeroad(absl::StrCat("triplets --characters ", dir_, "/characters.txt --animations ",
                                dir_, "/clips --out ", dir_, "/out --count 6 --scale 0.5")),
            0);
  PT_ASSERT_OK_AND_ASSIGN(const std::string table,
                          pipeline::ReadFileBytes(dir_ + "/out/triplets.tsv", 1 << 20));
  const std::vector<std::string> rows = absl::StrSplit(table, '\n', absl::SkipEmpty());
  ASSERT_EQ(rows.size(), 7u);
  EXPECT_EQ(rows[0], "id\tsource\tsource_clip\tsource_frame\ttarget\ttarget_clip\ttarget_frame");

  std::vector<std::pair<std::string, ZeroAdModel>> props;
  ZeroAdModel hat;
  hat.mesh = pipeline::ParseObj("v 0 0 0\nv 0.1 0 0\nv 0 0.1 0.1\nf 1 2 3\n").value();
  props.emplace_back("head", hat);
  PT_ASSERT_OK_AND_ASSIGN(const pipeline::ZeroAdCharacter a,
                          pipeline::ZeroAdCharacter::Make(Body(1.0f), std::move(props)));
  PT_ASSERT_OK_AND_ASSIGN(const pipeline::ZeroAdCharacter b,
                          pipeline::ZeroAdCharacter::Make(Body(1.3f), {}));
  const std::vector<std::vector<BoneState>> idle = {Turned(3, 10), Turned(3, 40)};
  const std::vector<std::vector<BoneState>> walk = {Turned(32, 30), Turned(30, -20), Turned(0, 90)};
  for (size_t i = 1; i < rows.size(); ++i) {
    const std::vector<std::string> f = absl::StrSplit(rows[i], '\t');
    ASSERT_EQ(f.size(), 7u) << rows[i];
    EXPECT_NE(f[1], f[4]) << "source and target are two characters";
    EXPECT_NE(f[2], f[5]) << "and take frames of two clips";
    for (const std::string& clip : {f[2], f[5]}) {
      EXPECT_TRUE(clip == "clips/idle.psa" || clip == "clips/walk/walk.psa") << clip;
    }
    const auto& clip = f[5] == "clips/idle.psa" ? idle : walk;
    const std::vector<BoneState>& target_frame = clip[std::stoi(f[6])];
    PT_ASSERT_OK_AND_ASSIGN(const pipeline::Mesh expected,
                            (f[1] == "a" ? a : b).Posed(target_frame, 0.5f));
    PT_ASSERT_OK_AND_ASSIGN(const pipeline::AttributedMesh truth,
                            pipeline::ReadMeshFile(absl::StrCat(dir_, "/out/", f[0], "_gt.obj")));
    PT_ASSERT_OK_AND_ASSIGN(const pipeline::AttributedMesh source,
                            pipeline::ReadMeshFile(absl::StrCat(dir_, "/out/", f[0], "_src.obj")));
    ASSERT_EQ(truth.mesh.num_vertices(), expected.num_vertices());
    EXPECT_EQ(source.mesh.num_vertices(), expected.num_vertices());
    EXPECT_TRUE(truth.mesh.V.isApprox(expected.V, 1e-6f)) << rows[i];
    EXPECT_EQ(truth.mesh.F, source.mesh.F);
  }
}

TEST_F(ZeroadTool, TrainingIdentitiesCarryKeypoints) {
  ASSERT_EQ(Zeroad(absl::StrCat("train --characters ", dir_, "/characters.txt --animations ",
                                dir_, "/clips --out ", dir_, "/root --poses 3")),
            0);
  for (const char* id : {"z_a", "z_b"}) {
    for (int p = 0; p < 3; ++p) {
      const std::string base = absl::StrCat(dir_, "/root/train/", id, "/000", p);
      PT_ASSERT_OK_AND_ASSIGN(const pipeline::MeshLabels labels, pipeline::ReadMeshLabels(base));
      EXPECT_EQ(labels.identity, id);
      EXPECT_EQ(labels.tree, "humanoid-24");
      EXPECT_EQ(labels.keypoints.rows(), 24);
      PT_ASSERT_OK_AND_ASSIGN(const pipeline::AttributedMesh mesh,
                              pipeline::ReadMeshFile(base + ".drc"));
      EXPECT_EQ(mesh.mesh.num_vertices(), std::string(id) == "z_a" ? 8 : 5);
    }
  }
}

TEST_F(ZeroadTool, BadInputGetsItsExitCode) {
  const std::string args = absl::StrCat(" --animations ", dir_, "/clips --out ", dir_, "/out");
  EXPECT_EQ(Zeroad("triplets" + args), 2) << "no --characters";
  EXPECT_EQ(Zeroad("shuffle --characters " + dir_ + "/characters.txt" + args), 2);
  EXPECT_EQ(Zeroad("triplets --characters " + dir_ + "/missing.txt" + args), 3);
  Write(dir_ + "/one.txt", "a a.pmd\n");
  EXPECT_EQ(Zeroad("triplets --characters " + dir_ + "/one.txt" + args), 3);
  Write(dir_ + "/broken.pmd", "PSMD");
  Write(dir_ + "/broken.txt", "a a.pmd\nb broken.pmd\n");
  EXPECT_EQ(Zeroad("triplets --characters " + dir_ + "/broken.txt" + args), 3);
  Write(dir_ + "/prop.txt", "a a.pmd tail=hat.pmd\nb b.pmd\n");
  EXPECT_EQ(Zeroad("triplets --characters " + dir_ + "/prop.txt" + args), 3);
}

}  // namespace
}  // namespace posetransfer
