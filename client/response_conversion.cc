#include "client/response_conversion.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace posetransfer::client {

absl::StatusOr<pipeline::AttributeValues> DenseWeights(const v1::SkinningWeights& w) {
  const int64_t nv = w.num_vertices(), k = w.joint_names_size();
  if (w.dense_size() > 0) {
    if (w.dense_size() != nv * k) return absl::InvalidArgumentError("dense weights do not match V x K");
    return pipeline::AttributeValues(Eigen::Map<const pipeline::AttributeValues>(w.dense().data(), nv, k));
  }
  const int64_t top = w.top_k();
  if (top <= 0 || w.joints_size() != nv * top || w.weights_size() != nv * top) {
    return absl::InvalidArgumentError("sparse weights do not match V x top_k");
  }
  pipeline::AttributeValues W = pipeline::AttributeValues::Zero(nv, k);
  for (int64_t v = 0; v < nv; ++v) {
    for (int64_t t = 0; t < top; ++t) {
      const uint32_t j = w.joints(static_cast<int>(v * top + t));
      if (j >= k) return absl::InvalidArgumentError(absl::StrCat("weights name joint ", j, " of ", k));
      W(v, j) += w.weights(static_cast<int>(v * top + t));
    }
  }
  return W;
}

absl::StatusOr<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> KeypointPositions(
    const v1::Keypoints& k) {
  if (k.positions_size() != 3 * k.joint_names_size()) {
    return absl::InvalidArgumentError("keypoints do not have 3 floats per joint");
  }
  return Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>>(
             k.positions().data(), k.joint_names_size(), 3)
      .cast<double>();
}

std::vector<Eigen::Matrix3d> RotationMatrices(const google::protobuf::RepeatedField<float>& r) {
  std::vector<Eigen::Matrix3d> out(r.size() / 9);
  for (size_t j = 0; j < out.size(); ++j) {
    out[j] = Eigen::Map<const Eigen::Matrix<float, 3, 3, Eigen::RowMajor>>(r.data() + 9 * j).cast<double>();
  }
  return out;
}

absl::StatusOr<pipeline::GltfRig> RigFromResponse(const v1::Keypoints& keypoints,
                                                  const pipeline::AttributeValues& weights) {
  pipeline::GltfRig rig;
  rig.joint_names.assign(keypoints.joint_names().begin(), keypoints.joint_names().end());
  rig.parents.assign(keypoints.parents().begin(), keypoints.parents().end());
  absl::StatusOr<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> joints = KeypointPositions(keypoints);
  if (!joints.ok()) return joints.status();
  rig.joints = joints->cast<float>();
  rig.weights = weights;
  if (rig.parents.size() != rig.joint_names.size() || rig.weights.cols() != rig.joints.rows()) {
    return absl::InvalidArgumentError("the server's skeleton and weights do not match");
  }
  return rig;
}

absl::StatusOr<pipeline::GltfRig> RigFromResponse(const v1::Keypoints& keypoints,
                                                  const v1::SkinningWeights& weights) {
  absl::StatusOr<pipeline::AttributeValues> W = DenseWeights(weights);
  if (!W.ok()) return W.status();
  return RigFromResponse(keypoints, *W);
}

bool FacingIsUnsure(const v1::Facing& facing) {
  return facing.origin() == v1::Facing::ORIGIN_ESTIMATED && facing.forward_size() == 3 &&
         facing.opposite_probability() > kUncertainFacingShare * facing.probability();
}

std::string FacingWarning(const v1::Facing& facing, const std::string& what,
                          const std::string& flag) {
  if (!FacingIsUnsure(facing)) return "";
  return absl::StrFormat(
      "warning: %s may face the other way: the model took its front to be (%.2f, %.2f, %.2f) "
      "at probability %.2f, the opposite at %.2f; if the result is posed from behind, give "
      "the axis it faces with %s",
      what, facing.forward(0), facing.forward(1), facing.forward(2), facing.probability(),
      facing.opposite_probability(), flag);
}

v1::Rig RigToProto(const RigFile& rig) {
  v1::Rig out;
  if (!rig.joint_names.empty()) {
    v1::Keypoints& joints = *out.mutable_joints();
    for (size_t j = 0; j < rig.joint_names.size(); ++j) {
      joints.add_joint_names(rig.joint_names[j]);
      for (int c = 0; c < 3; ++c) joints.add_positions(rig.joints(static_cast<Eigen::Index>(j), c));
    }
  }
  if (!rig.weight_names.empty()) {
    v1::SkinningWeights& weights = *out.mutable_weights();
    for (const std::string& name : rig.weight_names) weights.add_joint_names(name);
    weights.set_num_vertices(static_cast<int32_t>(rig.weights.rows()));
    weights.mutable_dense()->Add(rig.weights.data(), rig.weights.data() + rig.weights.size());
  }
  return out;
}

}  // namespace posetransfer::client
