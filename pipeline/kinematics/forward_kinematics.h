// Forward kinematics that keeps the source's bone lengths ("scalable", DESIGN.md §2
// item 2) and the per-bone rigid transforms that LBS blends.
#ifndef POSETRANSFER_PIPELINE_KINEMATICS_FORWARD_KINEMATICS_H_
#define POSETRANSFER_PIPELINE_KINEMATICS_FORWARD_KINEMATICS_H_

#include <ATen/core/Tensor.h>

#include "pipeline/skeleton/kinematic_tree.h"

namespace posetransfer::pipeline {

/// G_j = G_parent(j) L_j from local rotations (B, K, 3, 3); G_root = L_root.
/// Returns (B, K, 3, 3).
at::Tensor GlobalRotations(const KinematicTree& tree, const at::Tensor& local_rotations);

/// Posed joint positions (B, K, 3): J'_root = k_s[root] and J'_c = J'_j + G_j (k_s[c] -
/// k_s[j]) for every child c of j, from source joints k_s (B, K, 3) and global rotations
/// (B, K, 3, 3). Units and frame are the source's.
at::Tensor ForwardKinematics(const KinematicTree& tree, const at::Tensor& source_joints,
                             const at::Tensor& global_rotations);

/// Summed bone lengths (B,) of joints (B, K, 3) of `tree`: a skeleton's size, whatever its
/// pose. Same units as `joints`.
at::Tensor SummedBoneLength(const KinematicTree& tree, const at::Tensor& joints);

/// A_j = [G_j | J'_j - G_j k_s[j]] (B, K, 3, 4): maps a source-frame point near bone j
/// (the bone j -> c(j), or the leaf j) to the posed frame, x' = G_j x + t_j.
at::Tensor BoneTransforms(const at::Tensor& source_joints, const at::Tensor& global_rotations,
                          const at::Tensor& posed_joints);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_KINEMATICS_FORWARD_KINEMATICS_H_
