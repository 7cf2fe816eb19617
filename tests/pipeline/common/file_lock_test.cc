#include "pipeline/common/file_lock.h"

#include <unistd.h>

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "tests/testing/status_matchers.h"

namespace posetransfer::pipeline {
namespace {

using ::posetransfer::testing::StatusIs;

std::string LockPath() {
  return (std::filesystem::temp_directory_path() / ("pt_lock_" + std::to_string(::getpid())))
      .string();
}

TEST(FileLock, SecondHolderIsRefusedUntilTheFirstReleases) {
  const std::string path = LockPath();
  {
    auto first = FileLock::Acquire(path);
    ASSERT_TRUE(first.ok()) << first.status();
    const auto second = FileLock::Acquire(path);
    EXPECT_THAT(second.status(), StatusIs(absl::StatusCode::kFailedPrecondition));
    EXPECT_NE(second.status().message().find(path), std::string::npos);
  }
  EXPECT_TRUE(FileLock::Acquire(path).ok());
  std::filesystem::remove(path);
}

TEST(FileLock, UnopenablePathIsPermissionDenied) {
  EXPECT_THAT(FileLock::Acquire("/nonexistent-dir/lock").status(),
              StatusIs(absl::StatusCode::kPermissionDenied));
}

}  // namespace
}  // namespace posetransfer::pipeline
