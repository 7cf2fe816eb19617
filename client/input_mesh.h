// Mesh files as the CLI reads and uploads them: any supported format, in the file's own
// vertex order, and for glTF the whole scene so results can keep its rig and materials.
#ifndef POSETRANSFER_CLIENT_INPUT_MESH_H_
#define POSETRANSFER_CLIENT_INPUT_MESH_H_

#include <optional>
#include <string>

#include "absl/status/statusor.h"
#include "pipeline/codec/gltf_scene.h"
#include "pipeline/geometry/canonical_frame.h"
#include "pipeline/geometry/mesh.h"
#include "posetransfer/v1/posetransfer.pb.h"

namespace posetransfer::client {

struct InputMesh {
  std::string path;
  pipeline::Mesh mesh;                       // the file's vertex order, frame and units
  std::optional<pipeline::GltfScene> scene;  // .glb / .gltf inputs only
};

/// Reads OBJ / PLY / DRC / GLB / glTF (up to 2,000,000 vertices). Messages start with the
/// path; NotFound when it cannot be opened, InvalidArgument when it is not a usable mesh.
absl::StatusOr<InputMesh> ReadInputMesh(const std::string& path);

/// Encodes `mesh` for the wire as sequential Draco, which keeps its vertex order, so the
/// server's per-vertex answers line up with the user's file.
/// `orientation` sets the message's up and forward axes.
absl::Status FillUpload(const pipeline::Mesh& mesh, const pipeline::MeshOrientation& orientation,
                        v1::Mesh& out);

/// Reads the rig at `path` (ReadRig: a rig file, or a glTF file's skin through the joint
/// map at `joint_map`, empty for none) of a mesh with `vertices` vertices and puts it in
/// `out.rig` (an empty `path`: nothing to attach, OK): its joints, and for a `source` its weights (a target's are not used, so a
/// source's rig serves as a target's as it is). Messages start with the path: errors as
/// ReadRig, InvalidArgument when a source's weights are not one per vertex or a target's
/// rig has no joints.
absl::Status AttachRig(const std::string& path, const std::string& joint_map, int64_t vertices,
                       bool source, v1::Mesh& out);

}  // namespace posetransfer::client

#endif  // POSETRANSFER_CLIENT_INPUT_MESH_H_
