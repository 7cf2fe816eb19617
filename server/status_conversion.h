// The one place where absl::Status becomes grpc::Status (STYLE.md), and the way the
// server marks which request field a bad-input error is about.
#ifndef POSETRANSFER_SERVER_STATUS_CONVERSION_H_
#define POSETRANSFER_SERVER_STATUS_CONVERSION_H_

#include <string>

#include <grpcpp/support/status.h>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace posetransfer::server {

/// `status` with the request field it concerns attached (e.g. "source.draco"); the
/// message is prefixed with the field so plain-text clients see it too.
absl::Status WithField(const absl::Status& status, absl::string_view field);

/// The field WithField attached, or "" when none.
std::string FieldOf(const absl::Status& status);

/// `text` with every byte that is not part of well-formed UTF-8 written as \xNN.
std::string ValidUtf8(absl::string_view text);

/// Same code and message (made ValidUtf8); a status carrying a field gets a
/// google.rpc.Status with a google.rpc.BadRequest field violation in the
/// grpc-status-details-bin trailer.
grpc::Status ToGrpcStatus(const absl::Status& status);

}  // namespace posetransfer::server

#endif  // POSETRANSFER_SERVER_STATUS_CONVERSION_H_
