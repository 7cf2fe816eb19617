// Twist fixed by the skeleton itself. A bone's twist (its turn about its own direction) is
// invisible in its two joints, so the IK takes it from the twist network (DESIGN.md §2
// item 2); but where a hinge hangs below the bone, or two side joints branch off it, the
// joints show it: a thigh's twist is the one that puts the knee's bending plane where the
// target's shin lies, a chest's the one that turns the line between its collars as the
// target's. The IK uses such a reference where the skeleton shows the twist clearly.
//
// Shapes as in inverse_kinematics.h: joints (B, K, 3), one frame for source and target.
#ifndef POSETRANSFER_PIPELINE_KINEMATICS_TWIST_REFERENCES_H_
#define POSETRANSFER_PIPELINE_KINEMATICS_TWIST_REFERENCES_H_

#include <ATen/core/Tensor.h>

#include "pipeline/skeleton/kinematic_tree.h"

namespace posetransfer::pipeline {

/// A reference vector counts (weight > 0) once the sine of its angle to the bone is over
/// kTwistReferenceMinSine in both skeletons, and alone (weight 1) from
/// kTwistReferenceFullSine: below about 24 degrees of bend a detected shin says little
/// about the thigh's twist.
inline constexpr double kTwistReferenceMinSine = 0.4;   // 23.6 degrees
inline constexpr double kTwistReferenceFullSine = 0.8;  // 53.1 degrees

/// (K, 2) int64: row j holds the joints (a, b) whose vector a -> b fixes j's twist, or
/// (-1, -1). The root has none (the IK fits it to all its bones). A joint whose primary
/// child is a hinge (a name ending in "_knee" or "_elbow", which bends in a plane fixed in
/// its parent's frame) takes that child's bone (hip: knee -> ankle); a joint with exactly
/// two children besides its primary one (a chest with its collars or front shoulders)
/// takes the vector from the second to the first. Undefined when no joint of `tree` has
/// one.
at::Tensor TwistReferences(const KinematicTree& tree);

/// The twist (B, n, 2) (cos, sin) about the bones `bone` (B, n, 3) that the IK applies
/// before the swing: the rotation about `bone` taking the source reference `source_ref`
/// (B, n, 3) to `target_ref` (B, n, 3), the target's reference in the frame the swing
/// maps from (swing^T parent_global^T t_ref), both seen along the bone. It is blended
/// with `given` (B, n, 2; undefined = no twist) by a weight from the sine of the smaller
/// of the two references' angles to the bone (0 up to kTwistReferenceMinSine, 1 from
/// kTwistReferenceFullSine, linear between); where `has_reference` (n,) bool is false,
/// `given` alone. Unnormalised (TwistRotation normalises).
at::Tensor ReferenceTwist(const at::Tensor& bone, const at::Tensor& source_ref,
                          const at::Tensor& target_ref, const at::Tensor& has_reference,
                          const at::Tensor& given);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_KINEMATICS_TWIST_REFERENCES_H_
