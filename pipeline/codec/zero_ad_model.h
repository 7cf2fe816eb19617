// 0 A.D.'s skinned models (PMD, versions 3 and 4) and skeletal animations (PSA, version
// 1), as Debian's 0ad-data package ships them (public.zip: art/meshes/**/*.pmd,
// art/animation/**/*.psa; the formats are on the project's wiki, "PMD File Format" and
// "PSA File Format"). Both are little-endian binary files.
//
// Conventions: positions are in the file's model frame and units (+Y up); a bone state
// maps bone-frame points to model-frame points, x' = R x + t. A PMD stores its vertices
// in the bind pose, with every bone's bind state; a PSA stores, for every frame, every
// bone's state in the model frame (not relative to its parent), for the bones of one
// skeleton in that skeleton's order, the same order as the PMDs skinned to it. The files
// are left-handed: read as they are, a character faces -Z with its left on +X and its
// triangles wind clockwise seen from outside. MirrorZeroAdToRightHanded turns results into
// the pipeline's frame (pipeline/geometry/mesh.h).
#ifndef POSETRANSFER_PIPELINE_CODEC_ZERO_AD_MODEL_H_
#define POSETRANSFER_PIPELINE_CODEC_ZERO_AD_MODEL_H_

#include <array>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "pipeline/geometry/mesh.h"

namespace posetransfer::pipeline {

/// A rigid transform from a bone's (or prop point's) frame to its parent's, x' = R x + t.
struct BoneState {
  Eigen::Vector3f translation = Eigen::Vector3f::Zero();
  Eigen::Quaternionf rotation = Eigen::Quaternionf::Identity();

  Eigen::Vector3f Apply(const Eigen::Vector3f& x) const { return rotation * x + translation; }
};

/// Where other models attach: `state` maps the prop's frame to bone `bone`'s frame (the
/// model frame when `bone` is -1).
struct PropPoint {
  std::string name;
  BoneState state;
  int bone = -1;
};

struct ZeroAdModel {
  Mesh mesh;  // bind pose, model frame
  /// Per vertex, up to 4 bone indices into `bind_states` (-1 for none) and their weights
  /// (non-negative, summing to 1 over the used ones). Empty for a model without bones.
  std::vector<std::array<int, 4>> bones;
  std::vector<std::array<float, 4>> weights;
  std::vector<BoneState> bind_states;  // B bones, model frame
  std::vector<PropPoint> prop_points;
};

struct ZeroAdAnimation {
  int num_bones = 0;
  /// frames[f][b]: bone b's state at frame f, model frame.
  std::vector<std::vector<BoneState>> frames;
};

/// Mirrors model-frame positions (rows x, y, z) into the pipeline's right-handed frame:
/// z -> -z, so that a character faces +Z with its left on +X, and faces kept in their
/// order wind counter-clockwise seen from outside.
template <typename Rows>
void MirrorZeroAdToRightHanded(Rows* rows) {
  rows->col(2) *= -1;
}

/// Parses PMD bytes. InvalidArgument for a bad magic or version, a truncated body,
/// non-finite numbers, face or bone indices out of range, or a vertex of a skinned model
/// with no positive weight; ResourceExhausted past `limits`. The mesh is Validate()d.
absl::StatusOr<ZeroAdModel> ParseZeroAdModel(absl::string_view bytes,
                                             const MeshLimits& limits = {});

/// Parses PSA bytes. InvalidArgument for a bad magic or version, a truncated body, no
/// frames, or non-finite numbers.
absl::StatusOr<ZeroAdAnimation> ParseZeroAdAnimation(absl::string_view bytes);

/// The model's vertices (#V by 3, model frame) with its bones in the states `pose` (B,
/// model frame): linear blend skinning, v' = sum_i w_i S_i B_i^-1 v, with S_i the pose's
/// and B_i the bind state of bone i. A model without bones is returned as it is.
/// InvalidArgument when `pose` does not hold one state per bone.
absl::StatusOr<Vertices> PoseZeroAdModel(const ZeroAdModel& model,
                                         const std::vector<BoneState>& pose);

/// The model-frame transform of prop point `name` with the bones in the states `pose`
/// (the bind states when `pose` is empty). NotFound for an unknown name, InvalidArgument
/// for a pose of the wrong size.
absl::StatusOr<BoneState> PropPointState(const ZeroAdModel& model, absl::string_view name,
                                         const std::vector<BoneState>& pose);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_CODEC_ZERO_AD_MODEL_H_
