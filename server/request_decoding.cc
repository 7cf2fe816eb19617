#include "server/request_decoding.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "pipeline/codec/draco_codec.h"
#include "server/status_conversion.h"

namespace posetransfer::server {

absl::StatusOr<DecodedMesh> DecodeMesh(const v1::Mesh& in, const std::string& field,
                                       const RequestLimits& limits) {
  DecodedMesh out;
  const int axis = in.up_axis();
  if (axis < 0 || axis > v1::UP_AXIS_MINUS_X) {
    return WithField(absl::InvalidArgumentError(absl::StrCat("unknown up axis ", axis)),
                     field + ".up_axis");
  }
  // The proto's axes 1..6 are pipeline::UpAxis in the same order; 0 means +Y.
  out.orientation.up = static_cast<pipeline::UpAxis>(std::max(axis, 1) - 1);
  const int forward = in.forward_axis();
  if (forward < 0 || forward > v1::UP_AXIS_MINUS_X) {
    return WithField(absl::InvalidArgumentError(absl::StrCat("unknown forward axis ", forward)),
                     field + ".forward_axis");
  }
  if (forward != v1::UP_AXIS_UNSPECIFIED) {  // unspecified: the model estimates the facing
    out.orientation.forward = static_cast<pipeline::UpAxis>(forward - 1);
    if (absl::Status s = pipeline::ForwardYaw(out.orientation).status(); !s.ok()) {
      return WithField(s, field + ".forward_axis");
    }
  }
  if (in.draco().empty()) {
    return WithField(absl::InvalidArgumentError("empty; send a Draco-encoded triangle mesh"),
                     field + ".draco");
  }
  pipeline::DracoDecodeOptions options;
  options.max_bytes = limits.max_mesh_bytes;
  options.limits.max_vertices = limits.max_vertices;
  options.limits.max_faces = 2 * limits.max_vertices;
  absl::StatusOr<pipeline::AttributedMesh> decoded = pipeline::DecodeDraco(in.draco(), options);
  if (!decoded.ok()) return WithField(decoded.status(), field + ".draco");
  out.mesh = std::move(decoded->mesh);
  return out;
}

absl::StatusOr<OutputFormat> CheckOutput(const v1::OutputOptions& in, int joints,
                                         const std::string& field) {
  OutputFormat out;
  switch (in.weights_format()) {
    case v1::WEIGHTS_FORMAT_UNSPECIFIED:
    case v1::WEIGHTS_FORMAT_SPARSE:
      break;
    case v1::WEIGHTS_FORMAT_DENSE:
    case v1::WEIGHTS_FORMAT_NONE:
      out.weights = in.weights_format();
      break;
    default:
      return WithField(absl::InvalidArgumentError(
                           absl::StrCat("unknown weights format ", in.weights_format())),
                       field + ".weights_format");
  }
  if (in.top_k() != 0) out.top_k = in.top_k();
  if (out.top_k < 1 || out.top_k > joints) {
    return WithField(absl::InvalidArgumentError(absl::StrCat(
                         "top_k must be in [1, ", joints, "] for this model, got ", in.top_k())),
                     field + ".top_k");
  }
  if (in.position_bits() != 0 && (in.position_bits() < 8 || in.position_bits() > 30)) {
    return WithField(absl::InvalidArgumentError(absl::StrCat(
                         "position_bits must be 0 (lossless) or in [8, 30], got ", in.position_bits())),
                     field + ".position_bits");
  }
  out.position_bits = in.position_bits();
  return out;
}

}  // namespace posetransfer::server
