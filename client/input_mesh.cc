#include "client/input_mesh.h"

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "client/response_conversion.h"
#include "client/rig_file.h"
#include "pipeline/codec/draco_codec.h"
#include "pipeline/codec/mesh_file.h"

namespace posetransfer::client {
namespace {

constexpr int64_t kMaxVertices = 2'000'000;

absl::Status WithPath(const std::string& path, const absl::Status& s) {
  if (absl::StartsWith(s.message(), path)) return s;
  return absl::Status(s.code(), absl::StrCat(path, ": ", s.message()));
}

}  // namespace

absl::StatusOr<InputMesh> ReadInputMesh(const std::string& path) {
  InputMesh in;
  in.path = path;
  pipeline::MeshLimits limits;
  limits.max_vertices = kMaxVertices;
  limits.max_faces = 2 * kMaxVertices;
  if (pipeline::IsGltfPath(path)) {
    absl::StatusOr<pipeline::GltfScene> scene = pipeline::GltfScene::Read(path, limits);
    if (!scene.ok()) return WithPath(path, scene.status());
    in.mesh = scene->mesh();
    in.scene = *std::move(scene);
    return in;
  }
  pipeline::DracoDecodeOptions options;
  options.limits = limits;
  absl::StatusOr<pipeline::AttributedMesh> m = pipeline::ReadMeshFile(path, options);
  if (!m.ok()) return WithPath(path, m.status());
  in.mesh = std::move(m->mesh);
  return in;
}

absl::Status FillUpload(const pipeline::Mesh& mesh, const pipeline::MeshOrientation& orientation,
                        v1::Mesh& out) {
  absl::StatusOr<std::string> bytes = pipeline::EncodeDraco(mesh, {});
  if (!bytes.ok()) return bytes.status();
  out.set_draco(*std::move(bytes));
  // The proto's axes are pipeline::UpAxis in the same order, 1-based (0: unspecified).
  out.set_up_axis(static_cast<v1::UpAxis>(static_cast<int>(orientation.up) + 1));
  if (orientation.forward.has_value()) {
    out.set_forward_axis(static_cast<v1::UpAxis>(static_cast<int>(*orientation.forward) + 1));
  }
  return absl::OkStatus();
}

absl::Status AttachRig(const std::string& path, const std::string& joint_map, int64_t vertices,
                       bool source, v1::Mesh& out) {
  if (path.empty()) return absl::OkStatus();
  absl::StatusOr<RigFile> rig = ReadRig(path, joint_map);
  if (!rig.ok()) return rig.status();
  if (!source) {
    if (rig->joint_names.empty()) {
      return absl::InvalidArgumentError(absl::StrCat(path, ": no \"joints\" (a target's rig is its joints)"));
    }
    rig->weight_names.clear();
    rig->weights.resize(0, 0);
  }
  if (!rig->weight_names.empty() && rig->weights.rows() != vertices) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": weights for ", rig->weights.rows(),
                                                   " vertices, but the mesh has ", vertices));
  }
  *out.mutable_rig() = RigToProto(*rig);
  return absl::OkStatus();
}

}  // namespace posetransfer::client
