// Mesh files on disk: OBJ, PLY, Draco (.drc) and glTF (.glb / .gltf, see gltf_scene.h),
// chosen by content (PLY, Draco and GLB have magic bytes, glTF JSON starts with '{';
// anything else is read as OBJ) when reading and by extension when writing.
#ifndef POSETRANSFER_PIPELINE_CODEC_MESH_FILE_H_
#define POSETRANSFER_PIPELINE_CODEC_MESH_FILE_H_

#include <string>
#include "absl/strings/string_view.h"

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "pipeline/codec/draco_codec.h"
#include "pipeline/codec/vertex_attribute.h"

namespace posetransfer::pipeline {

enum class MeshFormat { kObj, kPly, kDraco, kGltf };

/// Format named by a path's extension (.obj, .ply, .drc, .glb, .gltf; case-insensitive), or
/// InvalidArgument naming the supported extensions.
absl::StatusOr<MeshFormat> MeshFormatFromPath(absl::string_view path);

/// Decodes mesh bytes of any supported format (detected from the content) and
/// Validate()s the result against `options.limits`; `options.max_bytes` caps the input.
absl::StatusOr<AttributedMesh> DecodeMeshBytes(absl::string_view bytes,
                                               const DracoDecodeOptions& options = {});

/// Reads and decodes a mesh file. NotFound when it cannot be opened, else as
/// DecodeMeshBytes.
absl::StatusOr<AttributedMesh> ReadMeshFile(const std::string& path,
                                            const DracoDecodeOptions& options = {});

/// Writes `mesh` in the format of `path`'s extension. Attributes are stored only in Draco
/// files; glTF files get a plain mesh (see WriteGltf for rigs). The file is written to a temporary name and renamed, so a failure never leaves
/// a half-written file at `path`.
absl::Status WriteMeshFile(const std::string& path, const AttributedMesh& mesh,
                           const DracoEncodeOptions& draco_options = {});

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_CODEC_MESH_FILE_H_
