// The target poses of `posetransfer motion`: mesh files, folders of them, and frames of
// glTF animations.
#ifndef POSETRANSFER_CLIENT_POSE_SOURCES_H_
#define POSETRANSFER_CLIENT_POSE_SOURCES_H_

#include <map>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "pipeline/codec/gltf_scene.h"
#include "pipeline/geometry/mesh.h"

namespace posetransfer::client {

/// One target pose: a whole mesh file, or animation 0 of a glTF file at `seconds`.
struct PoseSource {
  std::string path;
  bool animated = false;
  double seconds = 0;
};

class PoseReader;

/// Expands the command line's targets in order: a folder gives its mesh files (.obj .ply
/// .drc .glb .gltf) sorted by name; a glTF file with an animation gives one pose per
/// 1/`fps` seconds of its first animation, both ends included; any other path is one
/// pose. NotFound for a missing path, InvalidArgument for an empty folder or bad fps.
/// glTF files are parsed through `reader`, which keeps them for reading the poses.
absl::StatusOr<std::vector<PoseSource>> ExpandPoseSources(const std::vector<std::string>& args,
                                                          double fps, PoseReader& reader);

/// Reads poses, parsing each glTF file once.
class PoseReader {
 public:
  /// The pose's mesh in its file's vertex order and frame; errors start with the path.
  absl::StatusOr<pipeline::Mesh> Read(const PoseSource& pose);
  /// The parsed glTF file at `path` (parsed on first use).
  absl::StatusOr<const pipeline::GltfScene*> Scene(const std::string& path);

 private:
  std::map<std::string, pipeline::GltfScene> scenes_;
};

}  // namespace posetransfer::client

#endif  // POSETRANSFER_CLIENT_POSE_SOURCES_H_
