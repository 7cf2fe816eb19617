#include "pipeline/synth/pose_mesh.h"

#include <ATen/ATen.h>

#include "pipeline/kinematics/forward_kinematics.h"
#include "pipeline/kinematics/linear_blend_skinning.h"
#include "pipeline/kinematics/tensor_convert.h"

namespace posetransfer::pipeline::synth {

PosedMesh PoseRestMesh(const KinematicTree& tree, const Joints& rest_joints, const Vertices& V,
                       const AttributeValues& W, const Pose& pose) {
  const at::Tensor rest = JointsToTensor(rest_joints);              // (1, K, 3)
  const at::Tensor global = GlobalRotations(tree, RotationsToTensor(pose.local));
  const at::Tensor posed = ForwardKinematics(tree, rest, global);
  const at::Tensor A = BoneTransforms(rest, global, posed);
  const at::Tensor v = MatrixToTensor(V).unsqueeze(0);
  const at::Tensor w = MatrixToTensor(W).unsqueeze(0);
  PosedMesh out;
  out.V = TensorToMatrix(LinearBlendSkinning(v, w, A).squeeze(0)).cast<float>();
  out.joints = TensorToMatrix(posed.squeeze(0));
  return out;
}

}  // namespace posetransfer::pipeline::synth
