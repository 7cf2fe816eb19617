// posetransfer-synth's data set: procedural identities, posed training meshes and test
// pair lists with exact truth, deterministic for a seed.
//
// Layout under ROOT (all meshes Draco; sidecars as pipeline/data/mesh_record.h):
//   dataset.json                      options, identities (id, species, split, traits,
//                                     vertex counts, height) and counts
//   identities/ID.json                rest joints (K x 3), species, tree, split, traits
//   identities/ID_train.drc, _test.drc  rest meshes, per-vertex "skin_weights" (K columns)
//   train/ID/NNNN.drc + .json         training poses of training identities (train
//                                     resolution; 16-bit positions, order restored)
//   test/LIST/NNN_src|tgt|gt.drc + .json  test pairs (lossless, sequential); gt is the
//                                     source identity, at the source's resolution and
//                                     vertex order, in the target's joint rotations
//   test/LIST.json                    the pair list: tree and, per pair, the three bases,
//                                     source identity and resolutions
// Lists: "humanoid" (test resolution), "quadruped" (test resolution) and
// "cross_resolution" (source and target at different resolutions). Training and test
// identities come from disjoint seeds, and so do training and test poses; test sources
// are never in the rest pose.
#ifndef POSETRANSFER_PIPELINE_SYNTH_DATASET_WRITER_H_
#define POSETRANSFER_PIPELINE_SYNTH_DATASET_WRITER_H_

#include <cstdint>
#include <functional>
#include <string>

#include "absl/status/status.h"

namespace posetransfer::pipeline::synth {

struct DatasetOptions {
  uint64_t seed = 20261213;
  int train_humanoids = 120;
  int train_quadrupeds = 64;
  int test_humanoids = 12;
  int test_quadrupeds = 8;
  /// Posed training meshes per training identity (random poses and clip frames).
  int train_poses = 24;
  int humanoid_pairs = 200;
  int quadruped_pairs = 100;
  int cross_resolution_pairs = 100;
  /// Worker threads for meshing; 0 = UsableCpuCount() (affinity mask and cgroup quota).
  int threads = 0;

  /// InvalidArgument naming the first bad field.
  absl::Status Validate() const;
};

/// Writes the data set under `root` (created if missing). `progress` (may be empty)
/// receives one line per stage.
absl::Status GenerateDataset(const DatasetOptions& options, const std::string& root,
                             const std::function<void(const std::string&)>& progress);

}  // namespace posetransfer::pipeline::synth

#endif  // POSETRANSFER_PIPELINE_SYNTH_DATASET_WRITER_H_
