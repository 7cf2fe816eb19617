#ifndef POSETRANSFER_PIPELINE_COMMON_FILE_IO_H_
#define POSETRANSFER_PIPELINE_COMMON_FILE_IO_H_

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace posetransfer::pipeline {

/// Whole file as bytes. NotFound when it cannot be opened, ResourceExhausted when it is
/// longer than `max_bytes`, DataLoss when reading fails.
absl::StatusOr<std::string> ReadFileBytes(const std::string& path, int64_t max_bytes);

/// A PEM file (certificates, keys) read for the option named `flag` (e.g. "--tls_cert"),
/// which prefixes every message. NotFound when unreadable, InvalidArgument when the file
/// holds no PEM block.
absl::StatusOr<std::string> ReadPemFile(const std::string& path, absl::string_view flag);

/// Writes `bytes` to `path` through `path`.tmp, flushed, then renamed over `path`, so a
/// reader never sees a half-written file. PermissionDenied (with the reason) on failure;
/// the temporary file is removed.
absl::Status WriteFileAtomically(const std::string& path, absl::string_view bytes);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_COMMON_FILE_IO_H_
