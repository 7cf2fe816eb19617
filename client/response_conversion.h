// Server answers (posetransfer.v1 messages) as the matrices the CLI writes to files, and
// the rig files it sends as v1::Rig.
#ifndef POSETRANSFER_CLIENT_RESPONSE_CONVERSION_H_
#define POSETRANSFER_CLIENT_RESPONSE_CONVERSION_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "pipeline/codec/gltf_scene.h"
#include "client/rig_file.h"
#include "pipeline/codec/vertex_attribute.h"
#include "posetransfer/v1/posetransfer.pb.h"

namespace posetransfer::client {

/// #V by K weights from either wire format (dense, or sparse top-k with zeros elsewhere).
/// InvalidArgument when the message's sizes or joint indices are inconsistent.
absl::StatusOr<pipeline::AttributeValues> DenseWeights(const v1::SkinningWeights& w);

/// K by 3 joint positions; InvalidArgument unless there are 3 floats per joint name.
absl::StatusOr<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> KeypointPositions(
    const v1::Keypoints& k);

/// The K 3 x 3 row-major rotations of one JointRotations field (`local` or `global`).
std::vector<Eigen::Matrix3d> RotationMatrices(const google::protobuf::RepeatedField<float>& r);

/// A rig from the server's keypoints (with parents) and the #V by K weights of one mesh
/// (DenseWeights); InvalidArgument when they do not match.
absl::StatusOr<pipeline::GltfRig> RigFromResponse(const v1::Keypoints& keypoints,
                                                  const pipeline::AttributeValues& weights);
/// The same from the weights message.
absl::StatusOr<pipeline::GltfRig> RigFromResponse(const v1::Keypoints& keypoints,
                                                  const v1::SkinningWeights& weights);

/// A rig file as the request's v1::Rig of a mesh: its joints, and its weights dense over
/// their joint names (either may be absent).
v1::Rig RigToProto(const RigFile& rig);

/// Share of an estimated facing's probability its opposite must hold for FacingWarning.
inline constexpr double kUncertainFacingShare = 0.1;

/// Whether `facing` is an estimate whose opposite direction holds over
/// kUncertainFacingShare of its probability: one that may be a half turn off, or one the
/// detector's votes turned round.
bool FacingIsUnsure(const v1::Facing& facing);

/// A one-line warning (no newline) for a facing that FacingIsUnsure, naming the mesh as
/// `what` ("the target") and the CLI flag that gives its axis (`flag`); empty otherwise.
std::string FacingWarning(const v1::Facing& facing, const std::string& what,
                          const std::string& flag);

}  // namespace posetransfer::client

#endif  // POSETRANSFER_CLIENT_RESPONSE_CONVERSION_H_
