// glTF 2.0 scenes (.glb, .gltf) read as one triangle mesh, and written back with moved
// vertices so that everything else in the file (materials, UVs, skins, animations) is
// kept.
//
// Conventions: "world" positions are what a viewer shows for the scene's default pose:
// node transforms applied, and for skinned primitives the skin applied with the joints'
// current node transforms (glTF ignores the skinned mesh node's own transform). The mesh
// concatenates the triangle primitives of every mesh instance in scene-traversal order,
// each instance's vertices in its POSITION accessor's order. Units are the file's (glTF
// says metres), +Y is up (glTF's convention). Morph targets are not applied.
#ifndef POSETRANSFER_PIPELINE_CODEC_GLTF_SCENE_H_
#define POSETRANSFER_PIPELINE_CODEC_GLTF_SCENE_H_

#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "pipeline/geometry/mesh.h"

namespace posetransfer::pipeline {

/// A skeleton with skinning weights, bound to a mesh in the pose it has.
struct GltfRig {
  std::vector<std::string> joint_names;  // K names
  std::vector<int> parents;              // K parent indices, -1 for roots
  Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor> joints;  // K by 3, mesh frame
  /// #V by K, rows sum to 1; column k moves with joint k. A file holds the 4 largest per
  /// vertex (renormalised), as glTF's JOINTS_0 / WEIGHTS_0.
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> weights;
};

class GltfScene {
 public:
  /// Parses GLB bytes or glTF JSON; external buffers of a .gltf are looked up in
  /// `base_dir` (empty: none allowed). InvalidArgument for malformed files, accessors out
  /// of their buffers, out-of-range indices, sparse or Draco-compressed geometry, or no
  /// triangles; ResourceExhausted past `limits`.
  static absl::StatusOr<GltfScene> Parse(absl::string_view bytes, const std::string& base_dir,
                                         const MeshLimits& limits = {});
  /// Reads a .glb / .gltf file. NotFound when it cannot be opened, else as Parse.
  static absl::StatusOr<GltfScene> Read(const std::string& path, const MeshLimits& limits = {});

  GltfScene(GltfScene&&) noexcept;
  GltfScene& operator=(GltfScene&&) noexcept;
  ~GltfScene();

  /// The scene's triangles in the default pose, world positions (see the top).
  const Mesh& mesh() const;
  /// True when at least one primitive is skinned (the file carries a rig).
  bool has_skin() const;
  /// The scene's skin as a rig of mesh(): the skin's joint nodes in its joint order, named
  /// by their node names ("node N" for a node without one), each parented to its nearest
  /// ancestor among them (-1: none), at its world position in the default pose, and
  /// each vertex's weights over them (#V by J; rows sum to 1; a vertex the file leaves
  /// without weights goes wholly to its nearest joint). InvalidArgument unless every
  /// triangle primitive is skinned by one and the same skin.
  absl::StatusOr<GltfRig> Skin() const;

  /// Number of animations, and the length of animation `a` in seconds.
  int num_animations() const;
  double AnimationDuration(int a) const;
  /// mesh() posed by animation `a` at `seconds` (clamped to the animation's range):
  /// translation / rotation / scale channels, LINEAR (rotations slerped), STEP, and
  /// CUBICSPLINE through its key values. InvalidArgument for a bad `a`.
  absl::StatusOr<Mesh> Posed(int a, double seconds) const;

  /// Writes the scene to `path` (.glb binary, .gltf with embedded buffers) with mesh()'s
  /// vertices moved to `V` (#V by 3 world positions, mesh() order): positions are stored
  /// so that the written file, in its default pose, shows V (through the inverse of each
  /// vertex's node or skin transform); normals are recomputed and tangents dropped.
  /// InvalidArgument when V does not match or a vertex's skin transform is singular.
  absl::Status WriteWithVertices(const std::string& path, const Vertices& V) const;

  struct Data;  // the parsed document and its mesh instances (gltf_scene.cc)

 private:
  explicit GltfScene(std::unique_ptr<const Data> data);
  std::unique_ptr<const Data> data_;
};


/// Writes `mesh` as a new glTF file (.glb or .gltf by `path`'s extension), with `rig` as a
/// skin when given. `to_y_up` (3 by 3 rotation) is applied by a root node, so the file is
/// +Y up as glTF expects while the stored positions stay in the mesh's frame.
/// InvalidArgument when the rig does not match the mesh.
absl::Status WriteGltf(const std::string& path, const Mesh& mesh, const GltfRig* rig = nullptr,
                       const Eigen::Matrix3f& to_y_up = Eigen::Matrix3f::Identity());

/// True for paths ending in .glb or .gltf (case-insensitive).
bool IsGltfPath(absl::string_view path);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_CODEC_GLTF_SCENE_H_
