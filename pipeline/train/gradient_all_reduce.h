// Data-parallel training over processes with LibTorch's c10d Gloo backend: every rank
// computes gradients on its slice of the global batch, and AverageGradients makes each
// rank's gradients the mean over all ranks before the optimizer step, so W ranks with
// B/W meshes each step exactly like one process with B.
#ifndef POSETRANSFER_PIPELINE_TRAIN_GRADIENT_ALL_REDUCE_H_
#define POSETRANSFER_PIPELINE_TRAIN_GRADIENT_ALL_REDUCE_H_

#include <memory>
#include <string>
#include <vector>

#include <ATen/core/Tensor.h>

#include "absl/status/statusor.h"

namespace posetransfer::pipeline {

struct DistributedOptions {
  int world_size = 1;
  int rank = 0;
  /// Rank 0 hosts the rendezvous (a c10d TCPStore) at master_addr:master_port.
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;
  /// How long ranks wait for each other to join.
  int timeout_seconds = 300;

  /// InvalidArgument naming the first bad field.
  absl::Status Validate() const;
  /// world_size / rank / master_addr / master_port from WORLD_SIZE, RANK, MASTER_ADDR and
  /// MASTER_PORT where those are set (as torchrun and Kubernetes Jobs set them).
  void OverrideFromEnvironment();
};

class GradientAllReduce {
 public:
  /// Joins the group (blocks until all world_size ranks are there). Unavailable when the
  /// rendezvous fails or times out.
  static absl::StatusOr<std::unique_ptr<GradientAllReduce>> Create(const DistributedOptions& options);
  ~GradientAllReduce();

  /// Replaces every defined gradient of `parameters` by its mean over the ranks (one
  /// flattened all-reduce). Internal if the collective fails.
  absl::Status AverageGradients(const std::vector<at::Tensor>& parameters);

  /// Waits for every rank (e.g. before rank 0 publishes).
  absl::Status Barrier();

 private:
  struct Group;
  explicit GradientAllReduce(std::unique_ptr<Group> group);
  std::unique_ptr<Group> group_;
};

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_TRAIN_GRADIENT_ALL_REDUCE_H_
