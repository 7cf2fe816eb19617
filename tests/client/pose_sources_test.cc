#include "client/pose_sources.h"

#include <filesystem>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "pipeline/codec/mesh_file.h"
#include "tests/testing/status_matchers.h"
#include "tests/testing/test_meshes.h"

namespace posetransfer::client {
namespace {

using ::testing::ElementsAre;
using ::testing::Field;

TEST(ExpandPoseSources, FoldersGiveTheirMeshFilesSortedAndFilesStayInOrder) {
  const std::string dir = ::testing::TempDir() + "/pose_sources_test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir + "/poses");
  const pipeline::AttributedMesh sphere{testing::Icosphere(1), {}};
  for (const char* name : {"poses/b.obj", "poses/a.ply", "poses/c.glb", "single.obj"}) {
    ASSERT_THAT(pipeline::WriteMeshFile(dir + "/" + name, sphere), testing::IsOk());
  }
  std::ofstream(dir + "/poses/notes.txt") << "not a mesh";
  PoseReader reader;
  PT_ASSERT_OK_AND_ASSIGN(const std::vector<PoseSource> poses,
                          ExpandPoseSources({dir + "/single.obj", dir + "/poses"}, 30, reader));
  EXPECT_THAT(poses, ElementsAre(Field(&PoseSource::path, dir + "/single.obj"),
                                 Field(&PoseSource::path, dir + "/poses/a.ply"),
                                 Field(&PoseSource::path, dir + "/poses/b.obj"),
                                 Field(&PoseSource::path, dir + "/poses/c.glb")));
  EXPECT_FALSE(poses[3].animated);  // a glTF file without animations is one pose
  PT_ASSERT_OK_AND_ASSIGN(const pipeline::Mesh mesh, reader.Read(poses[3]));
  EXPECT_EQ(mesh.V, sphere.mesh.V);

  EXPECT_THAT(ExpandPoseSources({dir + "/missing"}, 30, reader).status(),
              testing::StatusIs(absl::StatusCode::kNotFound));
  std::filesystem::create_directories(dir + "/empty");
  EXPECT_THAT(ExpandPoseSources({dir + "/empty"}, 30, reader).status(),
              testing::StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(ExpandPoseSources({dir + "/single.obj"}, 0, reader).status(),
              testing::StatusIs(absl::StatusCode::kInvalidArgument));
}

}  // namespace
}  // namespace posetransfer::client
