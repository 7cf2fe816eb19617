#include "pipeline/data/mesh_record.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "pipeline/codec/mesh_file.h"
#include "tests/testing/status_matchers.h"
#include "tests/testing/test_meshes.h"

namespace posetransfer::pipeline {
namespace {

using ::posetransfer::testing::StatusIs;

TEST(MeshRecord, RoundTripsMeshAndLabels) {
  const std::string base =
      (std::filesystem::temp_directory_path() / ("pt_rec_" + std::to_string(::getpid())))
          .string();
  MeshLabels labels{"h_test_001", "humanoid", "humanoid-24", "test", "walk#03",
                    Keypoints::Random(24, 3), {}};
  for (int j = 0; j < 24; ++j) labels.local_rotations.push_back(Eigen::Matrix3d::Random());
  const Mesh mesh = testing::Icosphere(2);
  ASSERT_TRUE(WriteMeshRecord(base, {mesh, {}}, labels, {}).ok());
  PT_ASSERT_OK_AND_ASSIGN(const MeshLabels read, ReadMeshLabels(base));
  EXPECT_EQ(read.identity, "h_test_001");
  EXPECT_EQ(read.pose, "walk#03");
  EXPECT_EQ(read.keypoints, labels.keypoints);  // doubles round-trip exactly
  ASSERT_EQ(read.local_rotations.size(), 24u);
  EXPECT_EQ(read.local_rotations[5], labels.local_rotations[5]);
  PT_ASSERT_OK_AND_ASSIGN(const AttributedMesh m, ReadMeshFile(base + ".drc"));
  EXPECT_EQ(m.mesh.V, mesh.V);
  {
    std::ofstream broken(base + ".json");
    broken << "{\"identity\": 3";
  }
  EXPECT_THAT(ReadMeshLabels(base), StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(ReadMeshLabels(base + "_missing"), StatusIs(absl::StatusCode::kNotFound));
  std::filesystem::remove(base + ".json");
  std::filesystem::remove(base + ".drc");
}

}  // namespace
}  // namespace posetransfer::pipeline
