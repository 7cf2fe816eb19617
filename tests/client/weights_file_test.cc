#include "client/weights_file.h"

#include <cstring>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "pipeline/common/file_io.h"
#include "tests/testing/status_matchers.h"

namespace posetransfer::client {
namespace {

using ::testing::HasSubstr;

pipeline::AttributeValues Weights() {
  pipeline::AttributeValues W(3, 2);
  W << 1, 0, 0.25f, 0.75f, 0.5f, 0.5f;
  return W;
}

TEST(WriteWeightsFile, NpyHasAnAlignedHeaderAndRowMajorFloats) {
  const std::string path = ::testing::TempDir() + "/weights_test.npy";
  ASSERT_THAT(WriteWeightsFile(path, {"a", "b"}, Weights()), testing::IsOk());
  PT_ASSERT_OK_AND_ASSIGN(const std::string bytes, pipeline::ReadFileBytes(path, 1 << 20));
  ASSERT_EQ(bytes.substr(0, 8), std::string("\x93NUMPY\x01\x00", 8));
  const size_t header = static_cast<unsigned char>(bytes[8]) | static_cast<unsigned char>(bytes[9]) << 8;
  EXPECT_EQ((10 + header) % 64, 0u);
  EXPECT_THAT(bytes.substr(10, header), HasSubstr("'descr': '<f4', 'fortran_order': False, 'shape': (3, 2)"));
  EXPECT_EQ(bytes[10 + header - 1], '\n');
  ASSERT_EQ(bytes.size(), 10 + header + 6 * sizeof(float));
  float values[6];
  std::memcpy(values, bytes.data() + 10 + header, sizeof(values));
  EXPECT_THAT(values, ::testing::ElementsAre(1, 0, 0.25f, 0.75f, 0.5f, 0.5f));
}

TEST(WriteWeightsFile, CsvHasJointNamesThenOneRowPerVertex) {
  const std::string path = ::testing::TempDir() + "/weights_test.csv";
  ASSERT_THAT(WriteWeightsFile(path, {"hip", "knee"}, Weights()), testing::IsOk());
  PT_ASSERT_OK_AND_ASSIGN(const std::string text, pipeline::ReadFileBytes(path, 1 << 20));
  EXPECT_EQ(text, "hip,knee\n1,0\n0.25,0.75\n0.5,0.5\n");
}

TEST(WriteWeightsFile, RefusesOtherExtensionsAndMismatchedNames) {
  EXPECT_THAT(WriteWeightsFile(::testing::TempDir() + "/w.txt", {"a", "b"}, Weights()),
              testing::StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(".csv or .npy")));
  EXPECT_THAT(WriteWeightsFile(::testing::TempDir() + "/w.csv", {"a"}, Weights()),
              testing::StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("2 columns for 1")));
}

}  // namespace
}  // namespace posetransfer::client
