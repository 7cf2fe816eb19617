#include "pipeline/model/transfer.h"

#include <ATen/ATen.h>

#include "pipeline/kinematics/forward_kinematics.h"
#include "pipeline/kinematics/inverse_kinematics.h"
#include "pipeline/kinematics/linear_blend_skinning.h"
#include "pipeline/kinematics/rotation.h"

namespace posetransfer::pipeline {

TransferResult TransferPose(PoseTransferNet& net, const MeshAnalysis& source,
                            const MeshAnalysis& target, const at::Tensor& source_weights,
                            bool keep_source_orientation) {
  const KinematicTree& tree = net->tree();
  TransferResult r;
  r.weights = source_weights.defined() ? source_weights : net->Skin(source);
  const JointRotations ik =
      InverseKinematics(tree, source.keypoints, target.keypoints,
                        RelativeTwist(source.twist, target.twist),
                        {keep_source_orientation, net->twist_references()});
  r.local_rotations = ik.local;
  r.global_rotations = ik.global;
  r.joints = ForwardKinematics(tree, source.keypoints, ik.global);
  r.coarse = LinearBlendSkinning(source.points, r.weights,
                                 BoneTransforms(source.keypoints, ik.global, r.joints));
  r.refined = r.coarse + net->Refine(source, r.coarse);
  return r;
}

}  // namespace posetransfer::pipeline
