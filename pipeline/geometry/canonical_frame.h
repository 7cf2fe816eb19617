// The canonical frame the networks see: +Y up, centred on the bounding box, unit extent.
//
// A mesh in a client's frame x (any up axis, any unit) maps to canonical coordinates
//   y = (R x - c) / s
// where R turns the client's up axis onto +Y (a proper rotation, so handedness and the
// facing direction are kept: for a +Z-up file, (x, y, z) -> (x, z, -y), the glTF export
// convention), c is the centre of the bounding box of R x and s its largest side. The
// inverse x = R^T (s y + c) maps results back into the client's frame.
#ifndef POSETRANSFER_PIPELINE_GEOMETRY_CANONICAL_FRAME_H_
#define POSETRANSFER_PIPELINE_GEOMETRY_CANONICAL_FRAME_H_

#include "absl/strings/string_view.h"

#include <Eigen/Core>

#include <optional>

#include "absl/status/statusor.h"
#include "pipeline/geometry/mesh.h"

namespace posetransfer::pipeline {

/// Which direction of a client's coordinates points up.
enum class UpAxis { kPlusY, kPlusZ, kPlusX, kMinusY, kMinusZ, kMinusX };

/// Parses "+y", "y", "-z", ... (case-insensitive). InvalidArgument for anything else.
absl::StatusOr<UpAxis> ParseUpAxis(absl::string_view text);

/// Rotation that maps `up` onto +Y.
Eigen::Matrix3d UpAxisToYUp(UpAxis up);

/// What a client says about a mesh's frame: which axis is up and, when it knows,
/// which axis the character faces (its front; else the model estimates the facing).
struct MeshOrientation {
  UpAxis up = UpAxis::kPlusY;
  std::optional<UpAxis> forward;
};

/// (cos, sin) of the yaw about +Y that turns +Z onto `orientation.forward` once the mesh
/// is turned +Y up. InvalidArgument when forward is unset or not perpendicular to up.
absl::StatusOr<Eigen::Vector2d> ForwardYaw(const MeshOrientation& orientation);

/// A forward axis given as text ("+z", ...) for meshes whose up axis is `up`: nullopt for
/// "" (estimate the facing); InvalidArgument for unknown text or an axis not
/// perpendicular to up.
absl::StatusOr<std::optional<UpAxis>> ParseForwardAxis(absl::string_view text, UpAxis up);

struct CanonicalFrame {
  /// Client frame -> Y-up rotation.
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  /// Bounding-box centre after rotation, in client units.
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  /// Largest bounding-box side after rotation, in client units; always > 0.
  double scale = 1.0;
};

/// Fits the canonical frame of the #V by 3 vertex positions `V` given the client's up
/// axis. InvalidArgument when V is empty, not finite or has zero extent.
absl::StatusOr<CanonicalFrame> FitCanonicalFrame(const Vertices& V, UpAxis up);

/// Client frame -> canonical coordinates (#V by 3 in, #V by 3 out).
Vertices ToCanonical(const Vertices& V, const CanonicalFrame& frame);

/// Canonical coordinates -> client frame; the inverse of ToCanonical up to float rounding.
Vertices FromCanonical(const Vertices& V, const CanonicalFrame& frame);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_GEOMETRY_CANONICAL_FRAME_H_
