// Files the CLI writes from results: meshes in the user's format (glTF keeping the
// source's rig) and side-by-side previews.
#ifndef POSETRANSFER_CLIENT_RESULT_WRITER_H_
#define POSETRANSFER_CLIENT_RESULT_WRITER_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "client/input_mesh.h"
#include "pipeline/codec/gltf_scene.h"
#include "pipeline/geometry/canonical_frame.h"
#include "pipeline/geometry/mesh.h"

namespace posetransfer::client {

/// OK when `path` names a mesh format the CLI writes (.obj .ply .drc .glb .gltf).
absl::Status CheckOutputPath(const std::string& path);

/// Writes `source` with its vertices moved to #V by 3 `V` (source order and frame) to
/// `path`. For glTF outputs of a glTF source the source's scene is rewritten (rig,
/// materials, UVs, animations kept); for glTF outputs of other sources a new file carries
/// `rig` as its skin when given, turned +Y up from `up`. OBJ / PLY / DRC get the mesh.
absl::Status WriteResultMesh(const std::string& path, const InputMesh& source,
                             const pipeline::Vertices& V, const pipeline::GltfRig* rig,
                             pipeline::UpAxis up);

/// Renders `meshes` side by side (each turned +Y up from `up`, all at one scale) to a PNG.
absl::Status WritePreview(const std::string& path, const std::vector<pipeline::Mesh>& meshes,
                          pipeline::UpAxis up);

}  // namespace posetransfer::client

#endif  // POSETRANSFER_CLIENT_RESULT_WRITER_H_
