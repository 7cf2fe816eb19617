#include "client/bvh_writer.h"

#include <cmath>
#include <functional>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_replace.h"

namespace posetransfer::client {

Eigen::Vector3d ZxyEulerDegrees(const Eigen::Matrix3d& R) {
  // R = Rz Rx Ry: R(2,1) = sin x, R(0,1) = -sin z cos x, R(1,1) = cos z cos x,
  // R(2,0) = -cos x sin y, R(2,2) = cos x cos y.
  const double sx = std::clamp(R(2, 1), -1.0, 1.0);
  const double x = std::asin(sx);
  double y, z;
  if (std::abs(sx) < 1 - 1e-9) {
    z = std::atan2(-R(0, 1), R(1, 1));
    y = std::atan2(-R(2, 0), R(2, 2));
  } else {  // gimbal lock: only z + y (or z - y) is defined; put it all in z
    y = 0;
    z = std::atan2(R(1, 0), R(0, 0));
  }
  constexpr double kDegrees = 180.0 / M_PI;
  return Eigen::Vector3d(z, x, y) * kDegrees;
}

absl::StatusOr<std::string> FormatBvh(const BvhSkeleton& skeleton,
                                      const std::vector<BvhFrame>& frames,
                                      double frame_seconds) {
  const int k = static_cast<int>(skeleton.joint_names.size());
  if (k == 0 || static_cast<int>(skeleton.parents.size()) != k || skeleton.rest.rows() != k) {
    return absl::InvalidArgumentError("BVH: the skeleton's names, parents and rest positions differ in size");
  }
  std::vector<std::vector<int>> children(k);
  int root = -1;
  for (int j = 0; j < k; ++j) {
    const int p = skeleton.parents[j];
    if (p == -1) {
      if (root >= 0) return absl::InvalidArgumentError("BVH: the skeleton has more than one root");
      root = j;
    } else if (p < 0 || p >= k || p == j) {
      return absl::InvalidArgumentError(absl::StrCat("BVH: joint ", j, " has an invalid parent ", p));
    } else {
      children[p].push_back(j);
    }
  }
  if (root < 0) return absl::InvalidArgumentError("BVH: the skeleton has no root");
  for (size_t f = 0; f < frames.size(); ++f) {
    if (static_cast<int>(frames[f].local.size()) != k) {
      return absl::InvalidArgumentError(absl::StrCat("BVH: frame ", f, " has ", frames[f].local.size(),
                                                     " rotations for ", k, " joints"));
    }
  }
  std::string out = "HIERARCHY\n";
  std::vector<int> order;  // joints in channel order
  std::function<void(int, int)> write_joint = [&](int j, int depth) {
    const std::string pad(2 * depth, ' ');
    const std::string name = absl::StrReplaceAll(skeleton.joint_names[j], {{" ", "_"}});
    const Eigen::RowVector3d offset = j == root ? Eigen::RowVector3d::Zero()
                                                : Eigen::RowVector3d(skeleton.rest.row(j) - skeleton.rest.row(skeleton.parents[j]));
    absl::StrAppend(&out, pad, j == root ? "ROOT " : "JOINT ", name, "\n", pad, "{\n");
    absl::StrAppendFormat(&out, "%s  OFFSET %.6f %.6f %.6f\n", pad, offset.x(), offset.y(), offset.z());
    absl::StrAppend(&out, pad, j == root ? "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
                                         : "  CHANNELS 3 Zrotation Xrotation Yrotation\n");
    order.push_back(j);
    for (int c : children[j]) write_joint(c, depth + 1);
    if (children[j].empty()) absl::StrAppend(&out, pad, "  End Site\n", pad, "  {\n", pad, "    OFFSET 0 0 0\n", pad, "  }\n");
    absl::StrAppend(&out, pad, "}\n");
  };
  write_joint(root, 0);
  absl::StrAppendFormat(&out, "MOTION\nFrames: %d\nFrame Time: %.6f\n", frames.size(), frame_seconds);
  for (const BvhFrame& frame : frames) {
    absl::StrAppendFormat(&out, "%.6f %.6f %.6f", frame.root_position.x(), frame.root_position.y(),
                          frame.root_position.z());
    for (int j : order) {
      const Eigen::Vector3d e = ZxyEulerDegrees(frame.local[j]);
      absl::StrAppendFormat(&out, " %.6f %.6f %.6f", e.x(), e.y(), e.z());
    }
    out += "\n";
  }
  return out;
}

}  // namespace posetransfer::client
