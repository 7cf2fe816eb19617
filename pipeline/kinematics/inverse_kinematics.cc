#include "pipeline/kinematics/inverse_kinematics.h"

#include <vector>

#include <ATen/ATen.h>

#include "pipeline/kinematics/rotation.h"
#include "pipeline/kinematics/tree_levels.h"
#include "pipeline/kinematics/twist_references.h"

namespace posetransfer::pipeline {

JointRotations InverseKinematics(const KinematicTree& tree, const at::Tensor& source_joints,
                                 const at::Tensor& target_joints, const at::Tensor& twist,
                                 const InverseKinematicsOptions& options) {
  const int64_t k = tree.num_joints();
  TORCH_CHECK(source_joints.dim() == 3 && source_joints.size(1) == k &&
                  source_joints.size(2) == 3,
              "source joints must be (B, ", k, ", 3), got ", source_joints.sizes());
  TORCH_CHECK(target_joints.sizes() == source_joints.sizes(),
              "target joints must match the source joints ", source_joints.sizes(), ", got ",
              target_joints.sizes());
  const at::Tensor& references = options.twist_references;
  TORCH_CHECK(!references.defined() || (references.dim() == 2 && references.size(0) == k &&
                                        references.size(1) == 2),
              "twist references must be (", k, ", 2), got ", references.sizes());
  TORCH_CHECK(!twist.defined() || (twist.dim() == 3 && twist.size(0) == source_joints.size(0) &&
                                   twist.size(1) == k && twist.size(2) == 2),
              "twist must be (B, ", k, ", 2), got ", twist.sizes());

  const at::Tensor source_frame = RootFrameVectors(tree, source_joints);
  at::Tensor target = target_joints;
  at::Tensor root = KabschRotation(source_frame, RootFrameVectors(tree, target_joints));
  if (options.keep_source_orientation) {
    // t' = R^T t for every joint: the target, turned into the source's root orientation.
    target = at::matmul(target_joints, root);
    root = at::eye(3, source_joints.options()).expand_as(root);
  }

  std::vector<at::Tensor> local(k), global(k);
  local[0] = root;
  global[0] = root;
  for (const TreeLevel& level : TreeLevels(tree)) {
    const at::Tensor s = source_joints.index_select(1, level.bone_end) -
                         source_joints.index_select(1, level.bone_start);
    const at::Tensor t =
        target.index_select(1, level.bone_end) - target.index_select(1, level.bone_start);
    const at::Tensor parent_global = StackJoints(global, level.parents);  // (B, n, 3, 3)
    const at::Tensor b =
        at::matmul(parent_global.transpose(-1, -2), t.unsqueeze(-1)).squeeze(-1);
    // Leaves have no bone of their own to align: their swing is the identity.
    const at::Tensor aligned = at::where(level.is_leaf.view({1, -1, 1}), s, b);
    at::Tensor L = SwingRotation(s, aligned);
    at::Tensor level_twist =
        twist.defined() ? twist.index_select(1, level.joint_index) : at::Tensor();
    if (references.defined()) {
      const at::Tensor ends = references.index_select(0, level.joint_index);  // (n, 2)
      const at::Tensor has = ends.select(1, 0) >= 0;
      if (has.any().item<bool>()) {
        const at::Tensor from = ends.select(1, 0).clamp_min(0), to = ends.select(1, 1).clamp_min(0);
        const auto vector = [&](const at::Tensor& joints) {
          return joints.index_select(1, to) - joints.index_select(1, from);
        };
        // The target's reference where the twist acts: before this joint's swing.
        const at::Tensor target_ref =
            at::matmul(at::matmul(L.transpose(-1, -2), parent_global.transpose(-1, -2)),
                       vector(target).unsqueeze(-1))
                .squeeze(-1);
        level_twist = ReferenceTwist(s, vector(source_joints), target_ref, has, level_twist);
      }
    }
    if (level_twist.defined()) L = at::matmul(L, TwistRotation(s, level_twist));
    const at::Tensor G = at::matmul(parent_global, L);
    for (size_t i = 0; i < level.joints.size(); ++i) {
      local[level.joints[i]] = L.select(1, static_cast<int64_t>(i));
      global[level.joints[i]] = G.select(1, static_cast<int64_t>(i));
    }
  }
  return {at::stack(local, 1), at::stack(global, 1)};
}

}  // namespace posetransfer::pipeline
