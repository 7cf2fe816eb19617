// Model versions on disk, as DESIGN.md §5 lays them out (TF Serving / Triton style):
//   ROOT/<name>/<version>/model.pt       the PoseTransferNet parameters (torch::save)
//   ROOT/<name>/<version>/manifest.json  written last: format, tree, network options,
//                                        training config and metrics, and the sha256 and
//                                        size of every other file
// A version is written into ROOT/<name>/.tmp-<version>-<pid>/, every file fsynced, the
// manifest last, then the folder is renamed into place: readers never see half a version.
#ifndef POSETRANSFER_PIPELINE_MODEL_MODEL_REPOSITORY_H_
#define POSETRANSFER_PIPELINE_MODEL_MODEL_REPOSITORY_H_

#include <cstdint>
#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "pipeline/model/pose_transfer_net.h"

namespace posetransfer::pipeline {

struct PublishedModel {
  std::string directory;  // ROOT/<name>/<version>
  int64_t version = 0;
};

/// The highest version number among the numbered folders of ROOT/<name>; 0 when there
/// is none (or no such folder).
int64_t HighestModelVersion(const std::string& root, const std::string& name);

/// Publishes `net` as the next version (1 + HighestModelVersion) of ROOT/<name>.
/// `training_json` and `metrics_json` are JSON objects stored in the manifest.
absl::StatusOr<PublishedModel> PublishModelVersion(const std::string& root,
                                                   const std::string& name,
                                                   PoseTransferNet& net,
                                                   const std::string& training_json,
                                                   const std::string& metrics_json);

struct LoadedModel {
  PoseTransferNet net{nullptr};
  std::string tree;
  std::string manifest_json;
};

/// Loads and checks a version directory: the manifest parses, every listed file exists
/// with the recorded size and sha256, the tree is known and every parameter is finite.
/// NotFound for a missing directory or manifest (e.g. still being written),
/// DataLoss for checksum or size mismatches, InvalidArgument for malformed manifests or
/// non-finite weights. The network comes back in eval mode.
absl::StatusOr<LoadedModel> LoadModelVersion(const std::string& directory);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_MODEL_MODEL_REPOSITORY_H_
