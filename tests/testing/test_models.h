// Model versions for server tests: tiny untrained networks published through the real
// model repository (fast to load, real file layout, real checks).
#ifndef POSETRANSFER_TESTS_TESTING_TEST_MODELS_H_
#define POSETRANSFER_TESTS_TESTING_TEST_MODELS_H_

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"

namespace posetransfer::testing {

/// Publishes the next version of ROOT/<name> (humanoid-24 skeleton, widths 8/16/8,
/// seeded by `seed`) and returns its version number.
absl::StatusOr<int64_t> PublishTinyModel(const std::string& root, const std::string& name,
                                         uint64_t seed = 1);

}  // namespace posetransfer::testing

#endif  // POSETRANSFER_TESTS_TESTING_TEST_MODELS_H_
