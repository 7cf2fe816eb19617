// Stanford PLY: ascii, binary_little_endian and binary_big_endian; vertex x/y/z of any
// numeric type and a face list ("vertex_indices" or "vertex_index"); other elements and
// properties are skipped. Vertex order is the file's; polygons become triangle fans.
#ifndef POSETRANSFER_PIPELINE_CODEC_PLY_IO_H_
#define POSETRANSFER_PIPELINE_CODEC_PLY_IO_H_

#include <string>
#include "absl/strings/string_view.h"

#include "absl/status/statusor.h"
#include "pipeline/geometry/mesh.h"

namespace posetransfer::pipeline {

/// Parses PLY bytes. InvalidArgument for malformed headers, truncated bodies, bad
/// indices or element counts larger than the body can hold; not Validate()d.
absl::StatusOr<Mesh> ParsePly(absl::string_view bytes);

/// Binary little-endian PLY of `mesh` (float x y z, uchar/int face lists).
std::string FormatPly(const Mesh& mesh);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_CODEC_PLY_IO_H_
