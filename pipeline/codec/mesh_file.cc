#include "pipeline/codec/mesh_file.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "pipeline/codec/obj_io.h"
#include "pipeline/codec/ply_io.h"
#include "pipeline/common/status_macros.h"

namespace posetransfer::pipeline {

absl::StatusOr<MeshFormat> MeshFormatFromPath(absl::string_view path) {
  const std::string lower = absl::AsciiStrToLower(path);
  if (absl::EndsWith(lower, ".obj")) return MeshFormat::kObj;
  if (absl::EndsWith(lower, ".ply")) return MeshFormat::kPly;
  if (absl::EndsWith(lower, ".drc")) return MeshFormat::kDraco;
  return absl::InvalidArgumentError(
      absl::StrCat("unsupported mesh file '", path, "'; use .obj, .ply or .drc"));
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
  if (absl::StartsWith(bytes, "ply")) {
    PT_ASSIGN_OR_RETURN(out.mesh, ParsePly(bytes));
  } else {
    PT_ASSIGN_OR_RETURN(out.mesh, ParseObj(bytes));
  }
  PT_RETURN_IF_ERROR(out.mesh.Validate(options.limits));
  return out;
}

absl::StatusOr<AttributedMesh> ReadMeshFile(const std::string& path,
                                            const DracoDecodeOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return absl::NotFoundError(
        absl::StrCat("cannot open mesh file '", path, "': ", std::strerror(errno)));
  }
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size > options.max_bytes) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "mesh file '", path, "' is ", size, " bytes; at most ", options.max_bytes,
        " are accepted"));
  }
  in.seekg(0);
  std::string bytes(static_cast<size_t>(std::max<std::streamoff>(size, 0)), '\0');
  in.read(bytes.data(), size);
  if (!in) return absl::DataLossError(absl::StrCat("cannot read mesh file '", path, "'"));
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
  }
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) {
      std::remove(temporary.c_str());
      return absl::PermissionDeniedError(
          absl::StrCat("cannot write '", temporary, "': ", std::strerror(errno)));
    }
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    std::remove(temporary.c_str());
    return absl::PermissionDeniedError(
        absl::StrCat("cannot move '", temporary, "' to '", path, "': ", reason));
  }
  return absl::OkStatus();
}

}  // namespace posetransfer::pipeline
