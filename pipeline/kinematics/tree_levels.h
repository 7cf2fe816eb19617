// Index tensors that let the kinematics batch over all joints of one tree level.
#ifndef POSETRANSFER_PIPELINE_KINEMATICS_TREE_LEVELS_H_
#define POSETRANSFER_PIPELINE_KINEMATICS_TREE_LEVELS_H_

#include <vector>

#include <ATen/core/Tensor.h>

#include "pipeline/skeleton/kinematic_tree.h"

namespace posetransfer::pipeline {

/// The joints of one depth of a tree and what the IK/FK needs of each, as int64 tensors.
struct TreeLevel {
  std::vector<int> joints;   // the joints at this depth
  std::vector<int> parents;  // parent of each
  at::Tensor joint_index;    // (n,) joints
  at::Tensor parent_index;   // (n,) parents
  at::Tensor bone_start;     // (n,) j, or parent(j) for a leaf
  at::Tensor bone_end;       // (n,) primary child c(j), or j for a leaf
  at::Tensor is_leaf;        // (n,) bool
};

/// Levels 1..depth of `tree` (the root, level 0, is handled on its own), CPU tensors.
std::vector<TreeLevel> TreeLevels(const KinematicTree& tree);

/// Stacks per_joint[i] (each (B, ...)) for i in `joints` along a new dim 1: (B, n, ...).
at::Tensor StackJoints(const std::vector<at::Tensor>& per_joint, const std::vector<int>& joints);

/// Reference frame vectors of the root of `tree` from joint positions (B, K, 3): the bones
/// from the root to each of its children, plus the normalised cross product of each
/// consecutive pair scaled to the pair's mean length (so coplanar hips and spine still
/// fix all three axes). (B, P, 3); scales linearly with the joints.
at::Tensor RootFrameVectors(const KinematicTree& tree, const at::Tensor& joints);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_KINEMATICS_TREE_LEVELS_H_
