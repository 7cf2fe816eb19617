// Scalable inverse kinematics with twist-swing (DESIGN.md §2 item 2), batched over the
// batch B and, level by level, over the K joints of a kinematic tree.
//
// Joint positions are (B, K, 3) in one frame for source and target (any units: only
// bone directions enter, so scaling or translating the target changes nothing).
#ifndef POSETRANSFER_PIPELINE_KINEMATICS_INVERSE_KINEMATICS_H_
#define POSETRANSFER_PIPELINE_KINEMATICS_INVERSE_KINEMATICS_H_

#include <ATen/core/Tensor.h>

#include "pipeline/skeleton/kinematic_tree.h"

namespace posetransfer::pipeline {

struct InverseKinematicsOptions {
  /// When true the result keeps the source's root orientation: the target is first
  /// rotated so its root frame matches the source's, and the root rotation is I.
  bool keep_source_orientation = false;
  /// TwistReferences (K, 2) or undefined: where joint j has a reference, its twist comes
  /// from it (ReferenceTwist, blended with `twist` as the reference's angle to the bone
  /// says) instead of from `twist` alone.
  at::Tensor twist_references;
};

/// Per-joint rotations taking the source skeleton into the target's pose.
struct JointRotations {
  /// L_j relative to the parent's rotated frame (B, K, 3, 3); L_root == G_root.
  at::Tensor local;
  /// G_j = G_parent(j) L_j (B, K, 3, 3): maps source-frame directions near bone j to the
  /// posed frame.
  at::Tensor global;
};

/// For every joint j in tree order: b_j = G_parent^T t_j, L_j = Swing(s_j -> b_j)
/// Twist(s_j, phi_j), with s_j, t_j the bones j -> c(j) of source and target. Leaves
/// (no child bone) get L_j = Twist(u_j, phi_j) about their parent's bone u_j. The root's
/// rotation is the Kabsch fit of the source's root frame to the target's (or I, see
/// options).
///
/// `source_joints`, `target_joints`: (B, K, 3). `twist`: (B, K, 2), (cos, sin) of the
/// relative twist phi = phi_t - phi_s per joint (see RelativeTwist; column 0, the root,
/// is unused), or an undefined tensor for no twist. Throws c10::Error on bad shapes.
JointRotations InverseKinematics(const KinematicTree& tree, const at::Tensor& source_joints,
                                 const at::Tensor& target_joints, const at::Tensor& twist,
                                 const InverseKinematicsOptions& options = {});

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_KINEMATICS_INVERSE_KINEMATICS_H_
