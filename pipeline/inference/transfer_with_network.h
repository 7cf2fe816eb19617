// The runner's transfer for a network already in memory (the trainer's validation uses
// it on the network it is training). Includes LibTorch.
#ifndef POSETRANSFER_PIPELINE_INFERENCE_TRANSFER_WITH_NETWORK_H_
#define POSETRANSFER_PIPELINE_INFERENCE_TRANSFER_WITH_NETWORK_H_

#include "absl/status/statusor.h"
#include "pipeline/inference/pose_transfer_runner.h"
#include "pipeline/model/pose_transfer_net.h"

namespace posetransfer::pipeline {

/// Validate()s `mesh` with `limits`, canonicalises it (+`up` in) and runs the keypoint,
/// twist and skinning networks under NoGradGuard. The caller owns thread settings.
absl::StatusOr<AnalysisResult> AnalyzeWithNetwork(PoseTransferNet& net, const Mesh& mesh,
                                                  UpAxis up, const MeshLimits& limits = {});

/// IK, FK, LBS and refinement of two analyses made by `net`; output in the source's frame.
absl::StatusOr<RunnerResult> TransferWithNetwork(PoseTransferNet& net,
                                                 const MeshAnalysisHandle& source,
                                                 const MeshAnalysisHandle& target,
                                                 const TransferOptions& options);

/// Both steps for two +Y-up meshes.
absl::StatusOr<RunnerResult> TransferWithNetwork(PoseTransferNet& net, const Mesh& source,
                                                 const Mesh& target,
                                                 const TransferOptions& options,
                                                 const MeshLimits& limits = {});

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_INFERENCE_TRANSFER_WITH_NETWORK_H_
