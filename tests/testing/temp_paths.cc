#include "tests/testing/temp_paths.h"

#include <unistd.h>

#include <filesystem>

#include <gtest/gtest.h>

namespace posetransfer::testing {

std::string ProcessTempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("pt_" + name + "_" + std::to_string(::getpid())))
      .string();
}

std::string TestTempPath(const std::string& name) {
  const ::testing::TestInfo* test = ::testing::UnitTest::GetInstance()->current_test_info();
  return ProcessTempPath(name) + "_" + (test ? test->name() : "none");
}

}  // namespace posetransfer::testing
