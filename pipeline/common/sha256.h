// SHA-256 digests (OpenSSL), for model manifests and content-addressed caches.
#ifndef POSETRANSFER_PIPELINE_COMMON_SHA256_H_
#define POSETRANSFER_PIPELINE_COMMON_SHA256_H_

#include <string>

#include "absl/strings/string_view.h"

namespace posetransfer::pipeline {

/// Lowercase hex SHA-256 of `bytes` (64 characters).
std::string Sha256Hex(absl::string_view bytes);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_COMMON_SHA256_H_
