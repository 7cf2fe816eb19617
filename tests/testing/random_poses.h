// Random skeletons and poses for kinematics tests (LibTorch).
#ifndef POSETRANSFER_TESTS_TESTING_RANDOM_POSES_H_
#define POSETRANSFER_TESTS_TESTING_RANDOM_POSES_H_

#include <cstdint>

#include <ATen/ATen.h>

#include "pipeline/skeleton/kinematic_tree.h"

namespace posetransfer::testing {

/// Uniformly random rotations (..., 3, 3) of the given batch shape.
at::Tensor RandomRotations(at::IntArrayRef batch_shape, at::ScalarType dtype,
                           at::Generator& gen);

/// Random joint positions (B, K, 3): each joint offset from its parent by a random bone of
/// length 0.1-0.4 (units: metres).
at::Tensor RandomSkeleton(const pipeline::KinematicTree& tree, int64_t batch,
                          at::ScalarType dtype, at::Generator& gen);

/// A random pose of `source` (B, K, 3) with its exact answer.
struct RandomPose {
  at::Tensor local;   // (B, K, 3, 3): random at the root and inner joints, twist at leaves
  at::Tensor target;  // (B, K, 3) joints posed by FK
  at::Tensor twist;   // (B, K, 2) (cos, sin) of each joint's twist about its IK axis
};
RandomPose MakeRandomPose(const pipeline::KinematicTree& tree, const at::Tensor& source,
                          at::Generator& gen);

/// The axis the IK twists joint j about: its bone j -> c(j), or for a leaf its parent's
/// bone parent(j) -> j. (B, K, 3); row 0 (root) is zero.
at::Tensor TwistAxes(const pipeline::KinematicTree& tree, const at::Tensor& joints);

/// Largest absolute entry of x, as a double.
double MaxAbs(const at::Tensor& x);

/// Largest rotation angle (radians) of A^T B over all leading dims, in double.
double MaxAngleBetween(const at::Tensor& A, const at::Tensor& B);

}  // namespace posetransfer::testing

#endif  // POSETRANSFER_TESTS_TESTING_RANDOM_POSES_H_
