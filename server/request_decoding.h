// Request fields -> pipeline inputs, checked: the untrusted half of every RPC, free of
// LibTorch and of the model (fuzzed by tests/fuzz/request_fuzzer.cc).
#ifndef POSETRANSFER_SERVER_REQUEST_DECODING_H_
#define POSETRANSFER_SERVER_REQUEST_DECODING_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "pipeline/geometry/canonical_frame.h"
#include "pipeline/codec/vertex_attribute.h"
#include "pipeline/data/mesh_record.h"
#include "pipeline/geometry/mesh.h"
#include "posetransfer/v1/posetransfer.pb.h"

namespace posetransfer::server {

struct RequestLimits {
  /// Most bytes of one Draco mesh.
  int64_t max_mesh_bytes = int64_t{64} << 20;
  /// Most vertices of one mesh (ResourceExhausted beyond).
  int64_t max_vertices = 200'000;
  /// Most targets of one TransferMotion call.
  int max_targets_per_motion = 256;
};

struct DecodedMesh {
  pipeline::Mesh mesh;  // validated: finite, in-range indices, within the limits
  pipeline::MeshOrientation orientation;  // forward axis checked perpendicular to up
};

/// Decodes and validates the mesh at request field `field` (e.g. "source").
/// InvalidArgument (bad bytes, axis, geometry) or ResourceExhausted (limits), with the
/// sub-field attached (status_conversion.h).
absl::StatusOr<DecodedMesh> DecodeMesh(const v1::Mesh& in, const std::string& field,
                                       const RequestLimits& limits);

/// A mesh's own rig from a request (v1::Rig), over a model's joints.
struct DecodedRig {
  std::optional<pipeline::Keypoints> joints;         // K by 3, the model's joint order,
                                                     // the mesh's frame and units
  std::optional<pipeline::AttributeValues> weights;  // #V by K, the model's joint order
};

/// The rig at request field `field` (e.g. "source.rig") of a mesh with `vertices`
/// vertices, for a model whose joints are `joint_names` of skeleton `tree`; `source`
/// false for a target, whose weights are refused. InvalidArgument naming the sub-field
/// (".joints" or ".weights") for unknown, repeated or (joints) missing joint names,
/// sizes that do not match, non-finite positions, and weights that ValidateGivenWeights
/// refuses.
absl::StatusOr<DecodedRig> DecodeRig(const v1::Rig& in, const std::vector<std::string>& joint_names,
                                     const std::string& tree, int64_t vertices, bool source,
                                     const std::string& field);

struct OutputFormat {
  v1::WeightsFormat weights = v1::WEIGHTS_FORMAT_SPARSE;
  int top_k = 4;
  int position_bits = 0;  // 0: lossless
};

/// The output options at `field` for a model of `joints` joints; InvalidArgument naming
/// the sub-field for unknown formats, top_k outside [1, joints] or bad position_bits.
absl::StatusOr<OutputFormat> CheckOutput(const v1::OutputOptions& in, int joints,
                                         const std::string& field);

}  // namespace posetransfer::server

#endif  // POSETRANSFER_SERVER_REQUEST_DECODING_H_
