#include "pipeline/codec/mesh_file.h"

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"
#include "pipeline/codec/gltf_scene.h"
#include "pipeline/codec/obj_io.h"
#include "pipeline/codec/ply_io.h"
#include "pipeline/common/file_io.h"
#include "pipeline/common/status_macros.h"

namespace posetransfer::pipeline {

absl::StatusOr<MeshFormat> MeshFormatFromPath(absl::string_view path) {
  const std::string lower = absl::AsciiStrToLower(path);
  if (absl::EndsWith(lower, ".obj")) return MeshFormat::kObj;
  if (absl::EndsWith(lower, ".ply")) return MeshFormat::kPly;
  if (absl::EndsWith(lower, ".drc")) return MeshFormat::kDraco;
  if (IsGltfPath(lower)) return MeshFormat::kGltf;
  return absl::InvalidArgumentError(absl::StrCat("unsupported mesh file '", path,
                                                 "'; use .obj, .ply, .drc, .glb or .gltf"));
}

absl::StatusOr<AttributedMesh> DecodeMeshBytes(absl::string_view bytes,
                                               const DracoDecodeOptions& options) {
  if (static_cast<int64_t>(bytes.size()) > options.max_bytes) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "mesh data is ", bytes.size(), " bytes; at most ", options.max_bytes,
        " are accepted"));
  }
  if (absl::StartsWith(bytes, "DRACO")) return DecodeDraco(bytes, options);
  AttributedMesh out;
  if (absl::StartsWith(bytes, "glTF") || absl::StartsWith(absl::StripLeadingAsciiWhitespace(bytes), "{")) {
    PT_ASSIGN_OR_RETURN(const GltfScene scene, GltfScene::Parse(bytes, "", options.limits));
    out.mesh = scene.mesh();
  } else if (absl::StartsWith(bytes, "ply")) {
    PT_ASSIGN_OR_RETURN(out.mesh, ParsePly(bytes));
  } else {
    PT_ASSIGN_OR_RETURN(out.mesh, ParseObj(bytes));
  }
  PT_RETURN_IF_ERROR(out.mesh.Validate(options.limits));
  return out;
}

absl::StatusOr<AttributedMesh> ReadMeshFile(const std::string& path,
                                            const DracoDecodeOptions& options) {
  if (IsGltfPath(path)) {  // a .gltf may name buffers next to it
    PT_ASSIGN_OR_RETURN(const GltfScene scene, GltfScene::Read(path, options.limits));
    return AttributedMesh{scene.mesh(), {}};
  }
  PT_ASSIGN_OR_RETURN(const std::string bytes, ReadFileBytes(path, options.max_bytes));
  absl::StatusOr<AttributedMesh> mesh = DecodeMeshBytes(bytes, options);
  if (!mesh.ok()) {
    return absl::Status(mesh.status().code(),
                        absl::StrCat(path, ": ", mesh.status().message()));
  }
  return mesh;
}

absl::Status WriteMeshFile(const std::string& path, const AttributedMesh& mesh,
                           const DracoEncodeOptions& draco_options) {
  PT_ASSIGN_OR_RETURN(const MeshFormat format, MeshFormatFromPath(path));
  std::string bytes;
  switch (format) {
    case MeshFormat::kObj:
      bytes = FormatObj(mesh.mesh);
      break;
    case MeshFormat::kPly:
      bytes = FormatPly(mesh.mesh);
      break;
    case MeshFormat::kDraco: {
      PT_ASSIGN_OR_RETURN(bytes, EncodeDraco(mesh.mesh, mesh.attributes, draco_options));
      break;
    }
    case MeshFormat::kGltf:
      return WriteGltf(path, mesh.mesh);
  }
  return WriteFileAtomically(path, bytes);
}

}  // namespace posetransfer::pipeline
