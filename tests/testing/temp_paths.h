// Scratch paths for tests, unique per process (and per test where asked), under the
// system's temporary directory.
#ifndef POSETRANSFER_TESTS_TESTING_TEMP_PATHS_H_
#define POSETRANSFER_TESTS_TESTING_TEMP_PATHS_H_

#include <string>

namespace posetransfer::testing {

/// TMP/pt_<name>_<pid>.
std::string ProcessTempPath(const std::string& name);

/// TMP/pt_<name>_<pid>_<the running test's name>.
std::string TestTempPath(const std::string& name);

}  // namespace posetransfer::testing

#endif  // POSETRANSFER_TESTS_TESTING_TEMP_PATHS_H_
