#include "pipeline/geometry/canonical_frame.h"

#include <cmath>
#include <string>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"

namespace posetransfer::pipeline {

absl::StatusOr<UpAxis> ParseUpAxis(absl::string_view text) {
  const std::string t = absl::AsciiStrToLower(text);
  if (t == "y" || t == "+y") return UpAxis::kPlusY;
  if (t == "z" || t == "+z") return UpAxis::kPlusZ;
  if (t == "x" || t == "+x") return UpAxis::kPlusX;
  if (t == "-y") return UpAxis::kMinusY;
  if (t == "-z") return UpAxis::kMinusZ;
  if (t == "-x") return UpAxis::kMinusX;
  return absl::InvalidArgumentError(
      absl::StrCat("unknown up axis '", text, "'; use one of +y, +z, +x, -y, -z, -x"));
}

Eigen::Matrix3d UpAxisToYUp(UpAxis up) {
  Eigen::Matrix3d R;
  switch (up) {
    case UpAxis::kPlusY:
      R.setIdentity();
      break;
    case UpAxis::kPlusZ:  // (x, y, z) -> (x, z, -y): -90 degrees about X.
      R << 1, 0, 0, 0, 0, 1, 0, -1, 0;
      break;
    case UpAxis::kPlusX:  // (x, y, z) -> (-y, x, z): +90 degrees about Z.
      R << 0, -1, 0, 1, 0, 0, 0, 0, 1;
      break;
    case UpAxis::kMinusY:  // (x, y, z) -> (x, -y, -z): 180 degrees about X.
      R << 1, 0, 0, 0, -1, 0, 0, 0, -1;
      break;
    case UpAxis::kMinusZ:  // (x, y, z) -> (x, -z, y): +90 degrees about X.
      R << 1, 0, 0, 0, 0, -1, 0, 1, 0;
      break;
    case UpAxis::kMinusX:  // (x, y, z) -> (y, -x, z): -90 degrees about Z.
      R << 0, 1, 0, -1, 0, 0, 0, 0, 1;
      break;
  }
  return R;
}

absl::StatusOr<Eigen::Vector2d> ForwardYaw(const MeshOrientation& orientation) {
  if (!orientation.forward.has_value()) return absl::InvalidArgumentError("no forward axis");
  // The forward axis in client coordinates is +Y turned by the rotation that maps it to
  // +Y, inverted; then into the Y-up frame.
  const Eigen::Vector3d forward =
      UpAxisToYUp(*orientation.forward).transpose() * Eigen::Vector3d::UnitY();
  const Eigen::Vector3d f = UpAxisToYUp(orientation.up) * forward;
  if (std::abs(f.y()) > 0.5) {
    return absl::InvalidArgumentError("the forward axis must be perpendicular to the up axis");
  }
  // A yaw t about +Y turns +Z into (sin t, 0, cos t).
  return Eigen::Vector2d(f.z(), f.x());
}

absl::StatusOr<std::optional<UpAxis>> ParseForwardAxis(absl::string_view text, UpAxis up) {
  if (text.empty()) return std::optional<UpAxis>();
  absl::StatusOr<UpAxis> forward = ParseUpAxis(text);
  if (!forward.ok()) return forward.status();
  if (absl::Status s = ForwardYaw({up, *forward}).status(); !s.ok()) return s;
  return std::optional<UpAxis>(*forward);
}

absl::StatusOr<CanonicalFrame> FitCanonicalFrame(const Vertices& V, UpAxis up) {
  if (V.rows() == 0) return absl::InvalidArgumentError("cannot canonicalise an empty mesh");
  if (!V.allFinite()) {
    return absl::InvalidArgumentError("cannot canonicalise a mesh with non-finite vertices");
  }
  CanonicalFrame frame;
  frame.rotation = UpAxisToYUp(up);
  const Eigen::MatrixXd rotated = V.cast<double>() * frame.rotation.transpose();
  const Eigen::RowVector3d lo = rotated.colwise().minCoeff();
  const Eigen::RowVector3d hi = rotated.colwise().maxCoeff();
  frame.center = (0.5 * (lo + hi)).transpose();
  frame.scale = (hi - lo).maxCoeff();
  if (!(frame.scale > 0.0) || !std::isfinite(frame.scale)) {
    return absl::InvalidArgumentError(
        "cannot canonicalise a mesh whose vertices all coincide (zero extent)");
  }
  return frame;
}

Vertices ToCanonical(const Vertices& V, const CanonicalFrame& frame) {
  const Eigen::MatrixXd rotated = V.cast<double>() * frame.rotation.transpose();
  return ((rotated.rowwise() - frame.center.transpose()) / frame.scale).cast<float>();
}

Vertices FromCanonical(const Vertices& V, const CanonicalFrame& frame) {
  const Eigen::MatrixXd scaled =
      (V.cast<double>() * frame.scale).rowwise() + frame.center.transpose();
  return (scaled * frame.rotation).cast<float>();
}

}  // namespace posetransfer::pipeline
