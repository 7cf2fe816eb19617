// BVH motion files from a skeleton and per-frame joint rotations.
//
// Conventions: +Y up, positions in the skeleton's units. The rest skeleton is the one the
// rotations are relative to (for pose transfer: the source's keypoints); each joint's
// rotation L_j turns its children's rest offsets (BVH's convention), so joint j of frame
// f lands at p_parent + (L_root ... L_parent) * (rest_j - rest_parent). Rotations are
// written as Z, X, Y Euler angles in degrees (R = Rz * Rx * Ry), the common BVH order.
#ifndef POSETRANSFER_CLIENT_BVH_WRITER_H_
#define POSETRANSFER_CLIENT_BVH_WRITER_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"

namespace posetransfer::client {

struct BvhSkeleton {
  std::vector<std::string> joint_names;  // K names (spaces become '_')
  std::vector<int> parents;              // K parents, -1 for the root (exactly one)
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> rest;  // K by 3 joint positions
};

struct BvhFrame {
  Eigen::Vector3d root_position;            // where the root joint is in this frame
  std::vector<Eigen::Matrix3d> local;       // K rotations L_j, relative to the parent
};

/// The BVH text. InvalidArgument when the skeleton is not one tree with one root, or a
/// frame does not have K rotations.
absl::StatusOr<std::string> FormatBvh(const BvhSkeleton& skeleton,
                                      const std::vector<BvhFrame>& frames,
                                      double frame_seconds);

/// Z, X, Y Euler angles in degrees with R = Rz(z) * Rx(x) * Ry(y), for a rotation matrix R.
Eigen::Vector3d ZxyEulerDegrees(const Eigen::Matrix3d& R);

}  // namespace posetransfer::client

#endif  // POSETRANSFER_CLIENT_BVH_WRITER_H_
