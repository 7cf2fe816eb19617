#include "pipeline/kinematics/forward_kinematics.h"

#include <vector>

#include <ATen/ATen.h>

#include "pipeline/kinematics/tree_levels.h"

namespace posetransfer::pipeline {
namespace {

void CheckRotations(const KinematicTree& tree, const at::Tensor& R, const char* what) {
  TORCH_CHECK(R.dim() == 4 && R.size(1) == tree.num_joints() && R.size(2) == 3 &&
                  R.size(3) == 3,
              what, " must be (B, ", tree.num_joints(), ", 3, 3), got ", R.sizes());
}

}  // namespace

at::Tensor SummedBoneLength(const KinematicTree& tree, const at::Tensor& joints) {
  std::vector<int64_t> child, parent;
  for (int j = 1; j < tree.num_joints(); ++j) {
    child.push_back(j);
    parent.push_back(tree.parents()[static_cast<size_t>(j)]);
  }
  const at::Tensor c = at::tensor(child, at::kLong), p = at::tensor(parent, at::kLong);
  return (joints.index_select(1, c) - joints.index_select(1, p)).norm(2, -1).sum(-1);
}

at::Tensor GlobalRotations(const KinematicTree& tree, const at::Tensor& local_rotations) {
  CheckRotations(tree, local_rotations, "local rotations");
  std::vector<at::Tensor> global(tree.num_joints());
  global[0] = local_rotations.select(1, 0);
  for (const TreeLevel& level : TreeLevels(tree)) {
    const at::Tensor G = at::matmul(StackJoints(global, level.parents),
                                    local_rotations.index_select(1, level.joint_index));
    for (size_t i = 0; i < level.joints.size(); ++i) {
      global[level.joints[i]] = G.select(1, static_cast<int64_t>(i));
    }
  }
  return at::stack(global, 1);
}

at::Tensor ForwardKinematics(const KinematicTree& tree, const at::Tensor& source_joints,
                             const at::Tensor& global_rotations) {
  CheckRotations(tree, global_rotations, "global rotations");
  TORCH_CHECK(source_joints.dim() == 3 && source_joints.size(1) == tree.num_joints() &&
                  source_joints.size(2) == 3,
              "source joints must be (B, ", tree.num_joints(), ", 3), got ",
              source_joints.sizes());
  std::vector<at::Tensor> posed(tree.num_joints());
  posed[0] = source_joints.select(1, 0);
  for (const TreeLevel& level : TreeLevels(tree)) {
    const at::Tensor& parent_index = level.parent_index;
    const at::Tensor offsets = source_joints.index_select(1, level.joint_index) -
                               source_joints.index_select(1, parent_index);
    const at::Tensor rotated =
        at::matmul(global_rotations.index_select(1, parent_index), offsets.unsqueeze(-1))
            .squeeze(-1);
    const at::Tensor J = StackJoints(posed, level.parents) + rotated;
    for (size_t i = 0; i < level.joints.size(); ++i) {
      posed[level.joints[i]] = J.select(1, static_cast<int64_t>(i));
    }
  }
  return at::stack(posed, 1);
}

at::Tensor BoneTransforms(const at::Tensor& source_joints, const at::Tensor& global_rotations,
                          const at::Tensor& posed_joints) {
  TORCH_CHECK(source_joints.sizes() == posed_joints.sizes(),
              "source and posed joints must match, got ", source_joints.sizes(), " and ",
              posed_joints.sizes());
  const at::Tensor translation =
      posed_joints -
      at::matmul(global_rotations, source_joints.unsqueeze(-1)).squeeze(-1);
  return at::cat({global_rotations, translation.unsqueeze(-1)}, -1);
}

}  // namespace posetransfer::pipeline
