// A character's rig on disk, for clients whose characters are rigged: a JSON object with
// its joints (the model's joint names, each at x, y, z in the mesh file's own frame and
// units) and optionally its skinning weights (one array per joint, a weight per vertex in
// the mesh file's vertex order as posetransfer reads it):
//   {"joints": {"pelvis": [0.0, 0.93, 0.01], ...},
//    "weights": {"pelvis": [1.0, 0.2, ...], "left_hip": [0.0, 0.8, ...], ...}}
// `posetransfer analyze --rig_out` writes one; `transfer --source_rig / --target_rig`
// and `motion --source_rig` send one with the mesh (v1::Rig), or the skin of a rigged
// glTF file (its bones renamed by a joint map: {"mixamorig:Hips": "pelvis", ...}).
#ifndef POSETRANSFER_CLIENT_RIG_FILE_H_
#define POSETRANSFER_CLIENT_RIG_FILE_H_

#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "pipeline/codec/gltf_scene.h"
#include "pipeline/codec/vertex_attribute.h"

namespace posetransfer::client {

struct RigFile {
  std::vector<std::string> joint_names;                               // J
  Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor> joints;     // J by 3
  std::vector<std::string> weight_names;                              // W (0: no weights)
  pipeline::AttributeValues weights;                                  // #V by W
};

/// Reads a rig file. NotFound when it cannot be opened; InvalidArgument (naming what is
/// wrong) for anything but an object with "joints" (name -> 3 finite numbers) and/or
/// "weights" (name -> one number per vertex, the same count for every joint).
absl::StatusOr<RigFile> ReadRigFile(const std::string& path);

/// A rig's bone names -> the model's joint names.
using JointMap = std::map<std::string, std::string>;

/// Reads a joint map: a JSON object of bone name -> joint name, no joint named twice.
/// NotFound / InvalidArgument as ReadRigFile.
absl::StatusOr<JointMap> ReadJointMap(const std::string& path);

/// A skin (GltfScene::Skin) as a rig file. Without `map` every bone is a joint of its own
/// name. With one, the bones it names are joints of the names it gives them, and the
/// weights of a bone it does not name go to its nearest named ancestor (fingers to the
/// hand, twist bones to their limb). InvalidArgument naming a weighted bone without a
/// named ancestor, or when no bone is named.
absl::StatusOr<RigFile> RigFileFromSkin(const pipeline::GltfRig& skin, const JointMap* map);

/// The rig at `path`: a rig file, or the skin of a .glb / .gltf file through the joint map
/// at `joint_map_path` (empty: none). Errors as ReadRigFile, GltfScene::Read and
/// ::Skin, ReadJointMap and RigFileFromSkin, each message starting with the path.
absl::StatusOr<RigFile> ReadRig(const std::string& path, const std::string& joint_map_path);

/// Writes `rig` to `path` atomically (joints and weights in their given order).
/// InvalidArgument when names and sizes do not match.
absl::Status WriteRigFile(const std::string& path, const RigFile& rig);

}  // namespace posetransfer::client

#endif  // POSETRANSFER_CLIENT_RIG_FILE_H_
