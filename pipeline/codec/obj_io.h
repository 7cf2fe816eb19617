// Wavefront OBJ text: positions and faces only (texture coordinates, normals, groups and
// materials are skipped). Vertex order is the file's "v" order; polygons are split into
// triangle fans in file order.
#ifndef POSETRANSFER_PIPELINE_CODEC_OBJ_IO_H_
#define POSETRANSFER_PIPELINE_CODEC_OBJ_IO_H_

#include <string>
#include "absl/strings/string_view.h"

#include "absl/status/statusor.h"
#include "pipeline/geometry/mesh.h"

namespace posetransfer::pipeline {

/// Parses OBJ text. Accepts "f a b c ...", "a/t", "a//n", "a/t/n" and negative (relative)
/// indices. InvalidArgument naming the line for malformed numbers or indices; the result
/// is not Validate()d (callers apply their own limits).
absl::StatusOr<Mesh> ParseObj(absl::string_view text);

/// OBJ text of `mesh` with 9 significant digits, enough to round-trip every float.
std::string FormatObj(const Mesh& mesh);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_CODEC_OBJ_IO_H_
