#include "pipeline/codec/mesh_file.h"

#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>

#include "tests/testing/status_matchers.h"
#include "tests/testing/test_meshes.h"

namespace posetransfer::pipeline {
namespace {

using ::posetransfer::testing::StatusIs;
using ::testing::HasSubstr;

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          (std::to_string(::getpid()) + "_" + name))
      .string();
}

TEST(MeshFile, EveryFormatRoundTripsInOrder) {
  const Mesh mesh = testing::Shuffled(testing::Icosphere(2), 1);
  for (const char* ext : {".obj", ".ply", ".drc", ".DRC", ".glb", ".gltf"}) {
    const std::string path = TempPath(std::string("round_trip") + ext);
    ASSERT_THAT(WriteMeshFile(path, {mesh, {}}), testing::IsOk());
    PT_ASSERT_OK_AND_ASSIGN(const AttributedMesh read, ReadMeshFile(path));
    EXPECT_EQ(read.mesh.V, mesh.V) << ext;
    EXPECT_EQ(read.mesh.F, mesh.F) << ext;
    std::filesystem::remove(path);
  }
}

TEST(MeshFile, ReadsTheRealDevelopmentSet) {
  PT_ASSERT_OK_AND_ASSIGN(const AttributedMesh mesh,
                          ReadMeshFile(testing::RealDevPath("00_src.obj")));
  EXPECT_EQ(mesh.mesh.num_vertices(), 1504);
}

TEST(MeshFile, ErrorsNameTheFile) {
  EXPECT_THAT(ReadMeshFile("/nonexistent/x.obj"), StatusIs(absl::StatusCode::kNotFound));
  const std::string path = TempPath("nan.obj");
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fputs("v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n", f);
    std::fclose(f);
  }
  EXPECT_THAT(ReadMeshFile(path),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("nan.obj: vertex 1")));
  EXPECT_THAT(ReadMeshFile(path, {.max_bytes = 10}),
              StatusIs(absl::StatusCode::kResourceExhausted));
  std::filesystem::remove(path);
  EXPECT_THAT(WriteMeshFile(TempPath("x.fbx"), {testing::Icosphere(0), {}}),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(".obj, .ply, .drc, .glb or .gltf")));
}

TEST(MeshFile, FailedWriteLeavesNoFile) {
  EXPECT_THAT(WriteMeshFile("/nonexistent-dir/out.obj", {testing::Icosphere(0), {}}),
              StatusIs(absl::StatusCode::kPermissionDenied));
  EXPECT_FALSE(std::filesystem::exists("/nonexistent-dir/out.obj"));
}

}  // namespace
}  // namespace posetransfer::pipeline
