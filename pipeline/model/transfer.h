// One pose transfer through the learned parts and the kinematics core (DESIGN.md §2):
// keypoints and twists of both meshes -> IK -> FK with the source's bone lengths -> LBS
// with the predicted weights -> refinement. All in the source's canonical frame.
#ifndef POSETRANSFER_PIPELINE_MODEL_TRANSFER_H_
#define POSETRANSFER_PIPELINE_MODEL_TRANSFER_H_

#include <ATen/core/Tensor.h>

#include "pipeline/model/pose_transfer_net.h"

namespace posetransfer::pipeline {

struct TransferResult {
  at::Tensor weights;           // (B, N, K) source skinning weights
  at::Tensor local_rotations;   // (B, K, 3, 3)
  at::Tensor global_rotations;  // (B, K, 3, 3)
  at::Tensor joints;            // (B, K, 3) posed joints
  at::Tensor coarse;            // (B, N, 3) LBS result
  at::Tensor refined;           // (B, N, 3) coarse + refinement
};

/// `source_weights` may be undefined (computed with net->Skin) or given to reuse an
/// analysis. `keep_source_orientation` as in InverseKinematicsOptions.
TransferResult TransferPose(PoseTransferNet& net, const MeshAnalysis& source,
                            const MeshAnalysis& target, const at::Tensor& source_weights,
                            bool keep_source_orientation = false);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_MODEL_TRANSFER_H_
