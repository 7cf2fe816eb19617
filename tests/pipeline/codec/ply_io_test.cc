#include "pipeline/codec/ply_io.h"

#include <cstring>

#include <gtest/gtest.h>

#include "tests/testing/status_matchers.h"
#include "tests/testing/test_meshes.h"

namespace posetransfer::pipeline {
namespace {

using ::posetransfer::testing::StatusIs;

TEST(PlyIo, BinaryRoundTripIsExact) {
  const Mesh mesh = testing::Shuffled(testing::Icosphere(3), 4);
  PT_ASSERT_OK_AND_ASSIGN(const Mesh parsed, ParsePly(FormatPly(mesh)));
  EXPECT_EQ(parsed.V, mesh.V);
  EXPECT_EQ(parsed.F, mesh.F);
}

TEST(PlyIo, ParsesAsciiWithExtraPropertiesAndElements) {
  const std::string text =
      "ply\nformat ascii 1.0\ncomment made by hand\nelement vertex 4\n"
      "property double x\nproperty double y\nproperty double z\nproperty uchar red\n"
      "element face 1\nproperty list uchar uint vertex_indices\nproperty int flags\n"
      "element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n"
      "0 0 0 255\n1 0 0 0\n1 1 0 0\n0 1 0.5 9\n4 0 1 2 3 7\n0 1\n";
  PT_ASSERT_OK_AND_ASSIGN(const Mesh mesh, ParsePly(text));
  ASSERT_EQ(mesh.num_vertices(), 4);
  ASSERT_EQ(mesh.num_faces(), 2);
  EXPECT_EQ(mesh.V(3, 2), 0.5f);
  EXPECT_EQ(mesh.F.row(1), Eigen::RowVector3i(0, 2, 3));
}

// An element without properties holds no bytes, so any row count it declares is read at
// once (a fuzzed header declaring 10^18 of them once looped over every row: a hang where
// the compiler keeps the empty loop, as the sanitizer build does).
TEST(PlyIo, SkipsElementsWithoutProperties) {
  const std::string text =
      "ply\nformat ascii 1.0\nelement junk 1000000000000000000\nelement vertex 3\n"
      "property float x\nproperty float y\nproperty float z\nelement face 1\n"
      "property list uchar int vertex_indices\nelement more 999999999999\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  PT_ASSERT_OK_AND_ASSIGN(const Mesh mesh, ParsePly(text));
  EXPECT_EQ(mesh.num_vertices(), 3);
  ASSERT_EQ(mesh.num_faces(), 1);
  EXPECT_EQ(mesh.F.row(0), Eigen::RowVector3i(0, 1, 2));
}

TEST(PlyIo, ParsesBigEndian) {
  std::string text =
      "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\n"
      "property list uchar int vertex_indices\nend_header\n";
  auto put = [&](const void* p, int n) {
    const char* c = static_cast<const char*>(p);
    for (int i = n - 1; i >= 0; --i) text.push_back(c[i]);
  };
  const float v[9] = {0, 0, 0, 2, 0, 0, 0, 3, 0};
  for (float f : v) put(&f, 4);
  text.push_back(3);
  for (int32_t i : {0, 1, 2}) put(&i, 4);
  PT_ASSERT_OK_AND_ASSIGN(const Mesh mesh, ParsePly(text));
  EXPECT_EQ(mesh.V(1, 0), 2.0f);
  EXPECT_EQ(mesh.V(2, 1), 3.0f);
  EXPECT_EQ(mesh.F.row(0), Eigen::RowVector3i(0, 1, 2));
}

TEST(PlyIo, RefusesCorruptFiles) {
  const std::string good = FormatPly(testing::Icosphere(1));
  EXPECT_THAT(ParsePly("ply\n"), StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(ParsePly(good.substr(0, good.size() - 5)),
              StatusIs(absl::StatusCode::kInvalidArgument));
  std::string huge = good;
  huge.replace(huge.find("vertex 42"), 9, "vertex 4200000000");
  EXPECT_THAT(ParsePly(huge), StatusIs(absl::StatusCode::kInvalidArgument));
  std::string bad_index = good;
  const int32_t out_of_range = 42;
  std::memcpy(bad_index.data() + bad_index.size() - 4, &out_of_range, 4);
  EXPECT_THAT(ParsePly(bad_index), StatusIs(absl::StatusCode::kInvalidArgument));
}

}  // namespace
}  // namespace posetransfer::pipeline
