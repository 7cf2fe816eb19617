// gMock matchers for absl::Status and absl::StatusOr.
#ifndef POSETRANSFER_TESTS_TESTING_STATUS_MATCHERS_H_
#define POSETRANSFER_TESTS_TESTING_STATUS_MATCHERS_H_

#include <gmock/gmock.h>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace posetransfer::testing {

inline const absl::Status& GetStatus(const absl::Status& s) { return s; }
template <typename T>
const absl::Status& GetStatus(const absl::StatusOr<T>& s) {
  return s.status();
}

MATCHER(IsOk, "is OK") {
  const absl::Status& s = GetStatus(arg);
  if (!s.ok()) *result_listener << "status: " << s;
  return s.ok();
}

MATCHER_P(StatusIs, code, "has status code " + absl::StatusCodeToString(code)) {
  const absl::Status& s = GetStatus(arg);
  *result_listener << "status: " << s;
  return s.code() == code;
}

MATCHER_P2(StatusIs, code, message_matcher,
           "has status code " + absl::StatusCodeToString(code)) {
  const absl::Status& s = GetStatus(arg);
  *result_listener << "status: " << s;
  return s.code() == code &&
         ::testing::ExplainMatchResult(message_matcher, std::string(s.message()),
                                       result_listener);
}

}  // namespace posetransfer::testing

#define PT_ASSERT_OK_AND_ASSIGN(lhs, expr)                                        \
  PT_ASSERT_OK_AND_ASSIGN_IMPL(PT_TEST_CONCAT(_pt_test_statusor_, __LINE__), lhs, \
                               expr)
#define PT_TEST_CONCAT_INNER(a, b) a##b
#define PT_TEST_CONCAT(a, b) PT_TEST_CONCAT_INNER(a, b)
#define PT_ASSERT_OK_AND_ASSIGN_IMPL(tmp, lhs, expr) \
  auto tmp = (expr);                                 \
  ASSERT_TRUE(tmp.ok()) << tmp.status();             \
  lhs = std::move(tmp).value()

#endif  // POSETRANSFER_TESTS_TESTING_STATUS_MATCHERS_H_
