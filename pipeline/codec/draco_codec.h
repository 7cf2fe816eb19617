// Draco encode/decode of meshes: the only place in the project that includes Draco.
//
// Vertex-order guarantee: DecodeDraco returns vertices in the order the encoder was
// given them, for every bitstream EncodeDraco writes:
//  - kSequential keeps Draco's point order as is (it never reorders);
//  - kEdgebreaker reorders points, so the encoder adds a uint32 generic attribute named
//    kOriginalIndexAttribute holding each point's original index, and the decoder puts
//    every vertex (and per-vertex attribute) back in place and renumbers the faces.
// Bitstreams from other encoders (e.g. Google's draco3d) without that attribute decode
// in Draco's decoded point order, which for sequential encoding is the input order.
// Face order is kept by kSequential only.
//
// Untrusted input: DecodeDraco checks the byte count before decoding and the mesh
// (counts, finiteness, indices) after; every malformed input returns InvalidArgument,
// oversized input ResourceExhausted.
#ifndef POSETRANSFER_PIPELINE_CODEC_DRACO_CODEC_H_
#define POSETRANSFER_PIPELINE_CODEC_DRACO_CODEC_H_

#include <cstdint>
#include <string>
#include "absl/strings/string_view.h"
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "pipeline/codec/vertex_attribute.h"
#include "pipeline/geometry/mesh.h"

namespace posetransfer::pipeline {

/// Metadata name of the generic attribute that records original vertex indices.
inline constexpr char kOriginalIndexAttribute[] = "posetransfer:original_index";

enum class DracoMethod {
  /// Larger, keeps vertex and face order, fastest.
  kSequential,
  /// Draco's default; 5-10x smaller at 11-14 position bits, reorders (and restores) order.
  kEdgebreaker,
};

struct DracoEncodeOptions {
  DracoMethod method = DracoMethod::kSequential;
  /// Position quantization bits in [1, 30], or 0 for lossless float positions.
  int position_bits = 0;
  /// Quantization bits of the generic float attributes in [1, 30], or 0 for lossless.
  int attribute_bits = 0;
  /// Draco's encoding/decoding speed trade-off in [0, 10] (10 fastest, least compressed).
  int speed = 5;

  /// InvalidArgument naming the first field out of range.
  absl::Status Validate() const;
};

struct DracoDecodeOptions {
  /// Inputs longer than this are refused (ResourceExhausted) before decoding. 64 MiB.
  int64_t max_bytes = int64_t{64} << 20;
  /// Limits checked on the decoded mesh.
  MeshLimits limits;
};

/// Encodes `mesh` with its per-vertex `attributes` (each #V rows, 1..127 columns, unique
/// non-empty names other than kOriginalIndexAttribute). InvalidArgument for an invalid
/// mesh, bad attributes or bad options; Internal if Draco fails.
absl::StatusOr<std::string> EncodeDraco(const Mesh& mesh,
                                        const std::vector<VertexAttribute>& attributes,
                                        const DracoEncodeOptions& options = {});

/// Decodes a Draco triangle mesh with its named generic float attributes (attributes
/// without a name are ignored). See the header comment for the order guarantee.
absl::StatusOr<AttributedMesh> DecodeDraco(absl::string_view bytes,
                                           const DracoDecodeOptions& options = {});

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_CODEC_DRACO_CODEC_H_
