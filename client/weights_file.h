// Skinning weights on disk: CSV (a header of joint names, then one row per vertex) or
// NumPy .npy (float32, shape (V, K), C order), chosen by the path's extension.
#ifndef POSETRANSFER_CLIENT_WEIGHTS_FILE_H_
#define POSETRANSFER_CLIENT_WEIGHTS_FILE_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "pipeline/codec/vertex_attribute.h"

namespace posetransfer::client {

/// OK for paths ending in .csv or .npy, else InvalidArgument naming both.
absl::Status CheckWeightsPath(absl::string_view path);

/// Writes #V by K `weights` (columns named by the K `joint_names`) to `path` atomically.
/// InvalidArgument for another extension or mismatched sizes; the file system's error
/// otherwise.
absl::Status WriteWeightsFile(const std::string& path, const std::vector<std::string>& joint_names,
                              const pipeline::AttributeValues& weights);

}  // namespace posetransfer::client

#endif  // POSETRANSFER_CLIENT_WEIGHTS_FILE_H_
