// Inference: meshes in, deformed source + skinning weights + keypoints + joint rotations
// out. Runs the networks at full resolution under NoGradGuard with an explicit thread
// count; no exception crosses this interface.
#ifndef POSETRANSFER_PIPELINE_INFERENCE_POSE_TRANSFER_RUNNER_H_
#define POSETRANSFER_PIPELINE_INFERENCE_POSE_TRANSFER_RUNNER_H_

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "pipeline/codec/vertex_attribute.h"
#include "pipeline/data/mesh_record.h"
#include "pipeline/geometry/canonical_frame.h"
#include "pipeline/geometry/mesh.h"
#include "pipeline/model/pose_transfer_net.h"

namespace posetransfer::pipeline {

struct RunnerOptions {
  /// Intra-op threads for LibTorch; 0 = the hardware concurrency.
  int threads = 0;
  /// Meshes larger than this are refused (ResourceExhausted).
  MeshLimits limits;
};

struct TransferOptions {
  UpAxis source_up = UpAxis::kPlusY;
  UpAxis target_up = UpAxis::kPlusY;
  /// Keep the source's global orientation instead of taking the target's.
  bool keep_source_orientation = false;
};

struct RunnerResult {
  Vertices V;                // #V_source by 3, the source's frame, units and vertex order
  AttributeValues weights;   // #V_source by K, rows sum to 1
  Keypoints source_keypoints, target_keypoints, result_keypoints;  // K by 3, each mesh's frame
  /// Per-joint rotations L_j (local) and G_j (global), in the canonical +Y-up frame.
  std::vector<Eigen::Matrix3d> local_rotations, global_rotations;
};

/// The transfer itself for an already loaded network (used by the runner and by the
/// trainer's validation); the caller owns thread settings. Validate()s both meshes with
/// `limits` first.
absl::StatusOr<RunnerResult> TransferWithNetwork(PoseTransferNet& net, const Mesh& source,
                                                 const Mesh& target,
                                                 const TransferOptions& options,
                                                 const MeshLimits& limits = {});

class PoseTransferRunner {
 public:
  /// Loads a model version directory (see model_repository.h).
  static absl::StatusOr<std::unique_ptr<PoseTransferRunner>> Load(const std::string& directory,
                                                                  const RunnerOptions& options);
  ~PoseTransferRunner();
  PoseTransferRunner(const PoseTransferRunner&) = delete;
  PoseTransferRunner& operator=(const PoseTransferRunner&) = delete;

  /// The source in the target's pose. InvalidArgument / ResourceExhausted for meshes that
  /// fail Validate(), Internal if the networks fail.
  absl::StatusOr<RunnerResult> Transfer(const Mesh& source, const Mesh& target,
                                        const TransferOptions& options) const;

  const std::string& tree() const;
  const std::string& manifest_json() const;

 private:
  struct State;
  explicit PoseTransferRunner(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_INFERENCE_POSE_TRANSFER_RUNNER_H_
