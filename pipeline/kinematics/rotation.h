// Batched, differentiable rotation primitives on LibTorch tensors.
//
// Conventions (stated once for the kinematics core): rotation matrices act on column
// vectors, v' = R v; "..." is any number of leading batch dimensions; angles in radians;
// every function works for float and double and is differentiable everywhere it is
// defined, including the parallel and anti-parallel special cases of SwingRotation.
// Functions throw c10::Error on shape mismatch (as LibTorch's own ops do); the pipeline's
// public entry points catch it.
#ifndef POSETRANSFER_PIPELINE_KINEMATICS_ROTATION_H_
#define POSETRANSFER_PIPELINE_KINEMATICS_ROTATION_H_

#include <ATen/core/Tensor.h>

namespace posetransfer::pipeline {

/// v (..., 3) -> [v]x (..., 3, 3), the cross-product matrix: [v]x w = v x w.
at::Tensor SkewMatrix(const at::Tensor& v);

/// Euclidean length over the last dimension, with a zero (not NaN) gradient at 0.
/// x (..., D) -> (...).
at::Tensor SafeNorm(const at::Tensor& x);

/// x / |x| over the last dimension; zero vectors stay zero. (..., D) -> (..., D).
at::Tensor SafeNormalize(const at::Tensor& x);

/// Rodrigues: rotation about the unit `axis` (..., 3) by the angle whose cosine and sine
/// are `cos_angle` and `sin_angle` (...): R = c I + s [u]x + (1 - c) u u^T. (..., 3, 3).
at::Tensor AxisAngleRotation(const at::Tensor& axis, const at::Tensor& cos_angle,
                             const at::Tensor& sin_angle);

/// The minimal ("swing") rotation taking the direction of `from` (..., 3) onto the
/// direction of `to` (..., 3); lengths are ignored. Parallel vectors give I; anti-parallel
/// vectors give the half turn about a fixed axis perpendicular to `from`; a zero vector
/// gives I. (..., 3, 3).
at::Tensor SwingRotation(const at::Tensor& from, const at::Tensor& to);

/// Rotation about `axis` (..., 3, any length) by the angle given as (cos, sin) in the
/// last dimension of `cos_sin` (..., 2); the pair is normalised first, so any non-zero
/// multiple is accepted (a zero pair means angle 0). (..., 3, 3).
at::Tensor TwistRotation(const at::Tensor& axis, const at::Tensor& cos_sin);

/// (cos, sin) of phi_t - phi_s from the (cos, sin) pairs of phi_s and phi_t, each
/// (..., 2), normalised first. (..., 2).
at::Tensor RelativeTwist(const at::Tensor& source_cos_sin, const at::Tensor& target_cos_sin);

/// Swing-twist decomposition R = Swing(u, R u) * Twist(u, phi): returns phi in (-pi, pi]
/// for rotations R (..., 3, 3) and twist axes `axis` (..., 3). (...).
at::Tensor TwistAngle(const at::Tensor& R, const at::Tensor& axis);

/// Rotation angle in [0, pi] of R (..., 3, 3), computed with atan2 so it stays accurate
/// near 0. (...).
at::Tensor RotationAngle(const at::Tensor& R);

/// Kabsch: the proper rotation R (..., 3, 3) minimising sum_p |R a_p - b_p|^2 over the
/// point pairs `a`, `b` (..., P, 3), already centred (as bone vectors are). The result
/// does not change when b is scaled by any positive factor. Needs the a_p to span 3-d;
/// callers with coplanar vectors add a cross product.
at::Tensor KabschRotation(const at::Tensor& a, const at::Tensor& b);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_KINEMATICS_ROTATION_H_
