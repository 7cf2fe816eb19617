#include "server/request_decoding.h"

#include <algorithm>
#include <unordered_map>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "pipeline/codec/draco_codec.h"
#include "pipeline/common/status_macros.h"
#include "pipeline/inference/given_rig.h"
#include "server/status_conversion.h"

namespace posetransfer::server {

absl::StatusOr<DecodedMesh> DecodeMesh(const v1::Mesh& in, const std::string& field,
                                       const RequestLimits& limits) {
  DecodedMesh out;
  const int axis = in.up_axis();
  if (axis < 0 || axis > v1::UP_AXIS_MINUS_X) {
    return WithField(absl::InvalidArgumentError(absl::StrCat("unknown up axis ", axis)),
                     field + ".up_axis");
  }
  // The proto's axes 1..6 are pipeline::UpAxis in the same order; 0 means +Y.
  out.orientation.up = static_cast<pipeline::UpAxis>(std::max(axis, 1) - 1);
  const int forward = in.forward_axis();
  if (forward < 0 || forward > v1::UP_AXIS_MINUS_X) {
    return WithField(absl::InvalidArgumentError(absl::StrCat("unknown forward axis ", forward)),
                     field + ".forward_axis");
  }
  if (forward != v1::UP_AXIS_UNSPECIFIED) {  // unspecified: the model estimates the facing
    out.orientation.forward = static_cast<pipeline::UpAxis>(forward - 1);
    if (absl::Status s = pipeline::ForwardYaw(out.orientation).status(); !s.ok()) {
      return WithField(s, field + ".forward_axis");
    }
  }
  if (in.draco().empty()) {
    return WithField(absl::InvalidArgumentError("empty; send a Draco-encoded triangle mesh"),
                     field + ".draco");
  }
  pipeline::DracoDecodeOptions options;
  options.max_bytes = limits.max_mesh_bytes;
  options.limits.max_vertices = limits.max_vertices;
  options.limits.max_faces = 2 * limits.max_vertices;
  absl::StatusOr<pipeline::AttributedMesh> decoded = pipeline::DecodeDraco(in.draco(), options);
  if (!decoded.ok()) return WithField(decoded.status(), field + ".draco");
  out.mesh = std::move(decoded->mesh);
  return out;
}

namespace {

// Each of `names` (a rig's) as its column in the model's `joint_names`; InvalidArgument
// for a name the model does not have or one given twice.
absl::StatusOr<std::vector<int>> ModelColumns(
    const google::protobuf::RepeatedPtrField<std::string>& names,
    const std::vector<std::string>& joint_names) {
  std::unordered_map<std::string, int> column;
  for (size_t j = 0; j < joint_names.size(); ++j) column[joint_names[j]] = static_cast<int>(j);
  std::vector<int> out;
  std::vector<bool> seen(joint_names.size(), false);
  for (const std::string& name : names) {
    const auto it = column.find(name);
    if (it == column.end()) {
      return absl::InvalidArgumentError(absl::StrCat("unknown joint '", name,
                                                     "'; this model's joints are ",
                                                     absl::StrJoin(joint_names, ", ")));
    }
    if (seen[it->second]) {
      return absl::InvalidArgumentError(absl::StrCat("joint '", name, "' is given twice"));
    }
    seen[it->second] = true;
    out.push_back(it->second);
  }
  return out;
}

absl::StatusOr<pipeline::Keypoints> DecodeRigJoints(const v1::Keypoints& in,
                                                    const std::vector<std::string>& joint_names,
                                                    const std::string& tree) {
  PT_ASSIGN_OR_RETURN(const std::vector<int> columns, ModelColumns(in.joint_names(), joint_names));
  if (in.positions_size() != 3 * in.joint_names_size()) {
    return absl::InvalidArgumentError(absl::StrCat(in.positions_size(), " positions for ",
                                                   in.joint_names_size(),
                                                   " joint names: give 3 (x, y, z) per joint"));
  }
  if (columns.size() != joint_names.size()) {
    std::vector<bool> given(joint_names.size(), false);
    for (int c : columns) given[c] = true;
    std::vector<std::string> missing;
    for (size_t j = 0; j < joint_names.size(); ++j) {
      if (!given[j]) missing.push_back(joint_names[j]);
    }
    return absl::InvalidArgumentError(
        absl::StrCat("every joint of the model is needed; missing ", absl::StrJoin(missing, ", ")));
  }
  pipeline::Keypoints K(static_cast<Eigen::Index>(joint_names.size()), 3);
  for (size_t i = 0; i < columns.size(); ++i) {
    for (int c = 0; c < 3; ++c) K(columns[i], c) = in.positions(static_cast<int>(3 * i) + c);
  }
  PT_RETURN_IF_ERROR(pipeline::ValidateGivenKeypoints(K, K.rows(), tree));
  return K;
}

absl::StatusOr<pipeline::AttributeValues> DecodeRigWeights(
    const v1::SkinningWeights& in, const std::vector<std::string>& joint_names, int64_t vertices) {
  PT_ASSIGN_OR_RETURN(const std::vector<int> columns, ModelColumns(in.joint_names(), joint_names));
  const int64_t named = static_cast<int64_t>(columns.size());
  if (named == 0) return absl::InvalidArgumentError("no joint names: name each weight column");
  if (in.num_vertices() != vertices) {
    return absl::InvalidArgumentError(absl::StrCat("num_vertices ", in.num_vertices(),
                                                   ", but the decoded mesh has ", vertices,
                                                   " vertices (one row each)"));
  }
  const bool dense = in.dense_size() > 0, sparse = in.joints_size() > 0 || in.weights_size() > 0;
  if (dense == sparse) {
    return absl::InvalidArgumentError(
        "give the weights either dense (V x J) or sparse (top_k, joints and weights)");
  }
  pipeline::AttributeValues W =
      pipeline::AttributeValues::Zero(vertices, static_cast<Eigen::Index>(joint_names.size()));
  if (dense) {
    if (in.dense_size() != vertices * named) {
      return absl::InvalidArgumentError(absl::StrCat(in.dense_size(), " dense weights, but ",
                                                     vertices, " vertices x ", named,
                                                     " joint names need ", vertices * named));
    }
    for (int64_t i = 0; i < vertices; ++i) {
      for (int64_t j = 0; j < named; ++j) W(i, columns[j]) = in.dense(static_cast<int>(i * named + j));
    }
  } else {
    const int64_t top_k = in.top_k();
    if (top_k < 1 || top_k > named) {
      return absl::InvalidArgumentError(
          absl::StrCat("top_k ", top_k, ": give 1 to the ", named, " joint names"));
    }
    if (in.joints_size() != vertices * top_k || in.weights_size() != vertices * top_k) {
      return absl::InvalidArgumentError(absl::StrCat(
          in.joints_size(), " joints and ", in.weights_size(), " weights, but ", vertices,
          " vertices x top_k ", top_k, " need ", vertices * top_k, " of each"));
    }
    for (int64_t e = 0; e < vertices * top_k; ++e) {
      const uint32_t j = in.joints(static_cast<int>(e));
      if (j >= static_cast<uint32_t>(named)) {
        return absl::InvalidArgumentError(
            absl::StrCat("joint index ", j, " out of range for ", named, " joint names"));
      }
      W(e / top_k, columns[j]) += in.weights(static_cast<int>(e));
    }
  }
  PT_RETURN_IF_ERROR(pipeline::ValidateGivenWeights(W, vertices, W.cols()));
  return W;
}

}  // namespace

absl::StatusOr<DecodedRig> DecodeRig(const v1::Rig& in, const std::vector<std::string>& joint_names,
                                     const std::string& tree, int64_t vertices, bool source,
                                     const std::string& field) {
  DecodedRig out;
  if (in.has_joints()) {
    absl::StatusOr<pipeline::Keypoints> joints = DecodeRigJoints(in.joints(), joint_names, tree);
    if (!joints.ok()) return WithField(joints.status(), field + ".joints");
    out.joints = *std::move(joints);
  }
  if (in.has_weights()) {
    if (!source) {
      return WithField(absl::InvalidArgumentError(
                           "a target's skinning weights are not used: send its joints only"),
                       field + ".weights");
    }
    absl::StatusOr<pipeline::AttributeValues> weights =
        DecodeRigWeights(in.weights(), joint_names, vertices);
    if (!weights.ok()) return WithField(weights.status(), field + ".weights");
    out.weights = *std::move(weights);
  }
  return out;
}

absl::StatusOr<OutputFormat> CheckOutput(const v1::OutputOptions& in, int joints,
                                         const std::string& field) {
  OutputFormat out;
  switch (in.weights_format()) {
    case v1::WEIGHTS_FORMAT_UNSPECIFIED:
    case v1::WEIGHTS_FORMAT_SPARSE:
      break;
    case v1::WEIGHTS_FORMAT_DENSE:
    case v1::WEIGHTS_FORMAT_NONE:
      out.weights = in.weights_format();
      break;
    default:
      return WithField(absl::InvalidArgumentError(
                           absl::StrCat("unknown weights format ", in.weights_format())),
                       field + ".weights_format");
  }
  if (in.top_k() != 0) out.top_k = in.top_k();
  if (out.top_k < 1 || out.top_k > joints) {
    return WithField(absl::InvalidArgumentError(absl::StrCat(
                         "top_k must be in [1, ", joints, "] for this model, got ", in.top_k())),
                     field + ".top_k");
  }
  if (in.position_bits() != 0 && (in.position_bits() < 8 || in.position_bits() > 30)) {
    return WithField(absl::InvalidArgumentError(absl::StrCat(
                         "position_bits must be 0 (lossless) or in [8, 30], got ", in.position_bits())),
                     field + ".position_bits");
  }
  out.position_bits = in.position_bits();
  return out;
}

}  // namespace posetransfer::server
