// Status propagation helpers in the style of Draco's RETURN_IF_ERROR / ASSIGN_OR_RETURN,
// for absl::Status and absl::StatusOr.
#ifndef POSETRANSFER_PIPELINE_COMMON_STATUS_MACROS_H_
#define POSETRANSFER_PIPELINE_COMMON_STATUS_MACROS_H_

#include "absl/status/status.h"
#include "absl/status/statusor.h"

/// Returns from the enclosing function when `expr` (an absl::Status) is not OK.
#define PT_RETURN_IF_ERROR(expr)               \
  do {                                         \
    const ::absl::Status _pt_status = (expr);  \
    if (!_pt_status.ok()) return _pt_status;   \
  } while (false)

#define PT_STATUS_CONCAT_INNER(a, b) a##b
#define PT_STATUS_CONCAT(a, b) PT_STATUS_CONCAT_INNER(a, b)

/// `PT_ASSIGN_OR_RETURN(auto x, Foo());` declares x from an absl::StatusOr, or returns
/// its error status from the enclosing function.
#define PT_ASSIGN_OR_RETURN(lhs, expr) \
  PT_ASSIGN_OR_RETURN_IMPL(PT_STATUS_CONCAT(_pt_statusor_, __LINE__), lhs, expr)
#define PT_ASSIGN_OR_RETURN_IMPL(tmp, lhs, expr) \
  auto tmp = (expr);                             \
  if (!tmp.ok()) return tmp.status();            \
  lhs = std::move(tmp).value()

#endif  // POSETRANSFER_PIPELINE_COMMON_STATUS_MACROS_H_
