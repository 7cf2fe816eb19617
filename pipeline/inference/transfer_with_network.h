// The runner's transfer for a network already in memory (the trainer's validation uses
// it on the network it is training). Includes LibTorch.
#ifndef POSETRANSFER_PIPELINE_INFERENCE_TRANSFER_WITH_NETWORK_H_
#define POSETRANSFER_PIPELINE_INFERENCE_TRANSFER_WITH_NETWORK_H_

#include "absl/status/statusor.h"
#include "pipeline/inference/pose_transfer_runner.h"
#include "pipeline/model/pose_transfer_net.h"

namespace posetransfer::pipeline {

/// What `net` reads of `mesh` in its canonical `frame` (ToCanonical): the vertices
/// (1, #V, 3) and, for a model that reads surface samples, SurfaceSamples (1, S, 3;
/// undefined otherwise); for a model with a crop refiner that runs (keypoint_crop_rounds
/// > 0), kCropSamples of them (1, kCropSamples, 3; else undefined). Floats.
struct NetworkInputs {
  at::Tensor points, samples, dense;
};
NetworkInputs CanonicalInputs(const PoseTransferNet& net, const Mesh& mesh,
                              const CanonicalFrame& frame);

/// Validate()s `mesh` with `limits`, canonicalises it (`orientation.up` in) and runs the
/// keypoint, twist and (for AnalysisRole::kSource) skinning networks under NoGradGuard;
/// a known forward axis replaces the facing estimate (InvalidArgument when it is not
/// perpendicular to up). `keypoints` and `weights` as PoseTransferRunner::Analyze. The
/// caller owns thread settings.
absl::StatusOr<AnalysisResult> AnalyzeWithNetwork(PoseTransferNet& net, const Mesh& mesh,
                                                  const MeshOrientation& orientation,
                                                  AnalysisRole role = AnalysisRole::kSource,
                                                  const MeshLimits& limits = {},
                                                  const Keypoints* keypoints = nullptr,
                                                  const AttributeValues* weights = nullptr);

/// IK, FK, LBS and refinement of two analyses made by `net`; output in the source's frame.
absl::StatusOr<RunnerResult> TransferWithNetwork(PoseTransferNet& net,
                                                 const MeshAnalysisHandle& source,
                                                 const MeshAnalysisHandle& target,
                                                 const TransferOptions& options);

/// Both steps for two meshes in the same `orientation` (the target as AnalysisRole::kTarget).
absl::StatusOr<RunnerResult> TransferWithNetwork(PoseTransferNet& net, const Mesh& source,
                                                 const Mesh& target,
                                                 const TransferOptions& options,
                                                 const MeshLimits& limits = {},
                                                 const MeshOrientation& orientation = {});

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_INFERENCE_TRANSFER_WITH_NETWORK_H_
