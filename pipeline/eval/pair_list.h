// Test pair lists written by posetransfer-synth (see pipeline/synth/dataset_writer.h).
#ifndef POSETRANSFER_PIPELINE_EVAL_PAIR_LIST_H_
#define POSETRANSFER_PIPELINE_EVAL_PAIR_LIST_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace posetransfer::pipeline {

struct PairEntry {
  std::string source, target, truth;  // absolute mesh record bases (no extension)
  std::string source_identity, target_identity;
  std::string source_resolution, target_resolution;
  std::string tree;
};

/// Reads ROOT/test/NAME.json. NotFound / InvalidArgument with the path.
absl::StatusOr<std::vector<PairEntry>> ReadPairList(const std::string& root,
                                                    const std::string& name);

/// Path of identity `id`'s rest mesh with skinning weights at `resolution`.
std::string IdentityRestMeshPath(const std::string& root, const std::string& id,
                                 const std::string& resolution);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_EVAL_PAIR_LIST_H_
