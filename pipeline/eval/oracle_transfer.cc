#include "pipeline/eval/oracle_transfer.h"

#include <ATen/ATen.h>

#include "pipeline/kinematics/forward_kinematics.h"
#include "pipeline/kinematics/inverse_kinematics.h"
#include "pipeline/kinematics/linear_blend_skinning.h"
#include "pipeline/kinematics/rotation.h"
#include "pipeline/kinematics/tensor_convert.h"

namespace posetransfer::pipeline {

OracleResult OracleTransfer(const KinematicTree& tree, const Vertices& source_V,
                            const AttributeValues& W, const MeshLabels& source,
                            const MeshLabels& target, bool use_twist) {
  const at::Tensor ks = JointsToTensor(source.keypoints);
  const at::Tensor kt = JointsToTensor(target.keypoints);
  at::Tensor twist;
  if (use_twist) {
    // The relative rotation from the source's pose to the target's, G' = G_t G_s^T, in
    // the IK's local form L'_j = G'_parent^T G'_j; its twist about the posed source bone
    // is what a perfect twist network would predict.
    const at::Tensor gs = GlobalRotations(tree, RotationsToTensor(source.local_rotations));
    const at::Tensor gt = GlobalRotations(tree, RotationsToTensor(target.local_rotations));
    const at::Tensor relative = at::matmul(gt, gs.transpose(-1, -2));
    std::vector<at::Tensor> local(tree.num_joints()), axes(tree.num_joints());
    for (int j = 0; j < tree.num_joints(); ++j) {
      const int p = tree.parents()[j];
      local[j] = p < 0 ? relative.select(1, j)
                       : at::matmul(relative.select(1, p).transpose(-1, -2), relative.select(1, j));
      axes[j] = p < 0 ? at::zeros({1, 3}, at::kDouble)
                : tree.is_leaf(j) ? ks.select(1, j) - ks.select(1, p)
                                  : ks.select(1, tree.primary_child()[j]) - ks.select(1, j);
    }
    const at::Tensor phi = TwistAngle(at::stack(local, 1), at::stack(axes, 1));
    twist = at::stack({phi.cos(), phi.sin()}, -1);
  }
  const JointRotations ik = InverseKinematics(tree, ks, kt, twist);
  const at::Tensor posed = ForwardKinematics(tree, ks, ik.global);
  const at::Tensor A = BoneTransforms(ks, ik.global, posed);
  const at::Tensor V = LinearBlendSkinning(MatrixToTensor(source_V).unsqueeze(0),
                                           MatrixToTensor(W).unsqueeze(0), A);
  OracleResult out;
  out.V = TensorToMatrix(V.squeeze(0)).cast<float>();
  out.keypoints = TensorToMatrix(posed.squeeze(0));
  return out;
}

}  // namespace posetransfer::pipeline
