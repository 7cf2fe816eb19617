#include "pipeline/data/zero_ad_character.h"


#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_cat.h"
#include "pipeline/common/status_macros.h"

namespace posetransfer::pipeline {
namespace {

// Merges the vertices of `model` that are equal in position and skinning: rewrites its
// mesh (first occurrences, in order; faces remapped, collapsed ones dropped) and its
// per-vertex skinning.
void MergeCoincidentVertices(ZeroAdModel* model) {
  const Eigen::Index n = model->mesh.V.rows();
  const bool skinned = !model->bones.empty();
  absl::flat_hash_map<std::string, int> first;
  std::vector<int> new_index(n);
  std::vector<int> kept;
  for (Eigen::Index v = 0; v < n; ++v) {
    std::string key(reinterpret_cast<const char*>(model->mesh.V.row(v).data()), 12);
    if (skinned) {
      key.append(reinterpret_cast<const char*>(model->bones[v].data()), 16);
      key.append(reinterpret_cast<const char*>(model->weights[v].data()), 16);
    }
    const auto [it, inserted] = first.emplace(std::move(key), static_cast<int>(kept.size()));
    if (inserted) kept.push_back(static_cast<int>(v));
    new_index[v] = it->second;
  }
  Vertices V(kept.size(), 3);
  std::vector<std::array<int, 4>> bones;
  std::vector<std::array<float, 4>> weights;
  for (size_t i = 0; i < kept.size(); ++i) {
    V.row(i) = model->mesh.V.row(kept[i]);
    if (skinned) {
      bones.push_back(model->bones[kept[i]]);
      weights.push_back(model->weights[kept[i]]);
    }
  }
  std::vector<Eigen::RowVector3i> faces;
  for (Eigen::Index f = 0; f < model->mesh.F.rows(); ++f) {
    const Eigen::RowVector3i t(new_index[model->mesh.F(f, 0)], new_index[model->mesh.F(f, 1)],
                               new_index[model->mesh.F(f, 2)]);
    if (t[0] != t[1] && t[1] != t[2] && t[0] != t[2]) faces.push_back(t);
  }
  model->mesh.V = std::move(V);
  model->mesh.F.resize(faces.size(), 3);
  for (size_t f = 0; f < faces.size(); ++f) model->mesh.F.row(f) = faces[f];
  model->bones = std::move(bones);
  model->weights = std::move(weights);
}

}  // namespace

absl::StatusOr<ZeroAdCharacter> ZeroAdCharacter::Make(
    ZeroAdModel body, std::vector<std::pair<std::string, ZeroAdModel>> props) {
  if (body.bind_states.empty()) {
    return absl::InvalidArgumentError("a character's body needs bones");
  }
  ZeroAdCharacter character;
  MergeCoincidentVertices(&body);
  std::vector<Faces> parts = {body.mesh.F};
  int offset = static_cast<int>(body.mesh.V.rows());
  for (auto& [point, model] : props) {
    if (!model.bind_states.empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat("the prop at '", point, "' has bones; props are rigid"));
    }
    PT_RETURN_IF_ERROR(PropPointState(body, point, {}).status());
    MergeCoincidentVertices(&model);
    parts.push_back(model.mesh.F.array() + offset);
    offset += static_cast<int>(model.mesh.V.rows());
    character.props_.push_back({point, std::move(model.mesh.V)});
  }
  Eigen::Index num_faces = 0;
  for (const Faces& F : parts) num_faces += F.rows();
  character.faces_.resize(num_faces, 3);
  num_faces = 0;
  for (const Faces& F : parts) {
    character.faces_.middleRows(num_faces, F.rows()) = F;
    num_faces += F.rows();
  }
  character.num_vertices_ = offset;
  character.body_ = std::move(body);
  return character;
}

absl::StatusOr<Mesh> ZeroAdCharacter::Posed(const std::vector<BoneState>& pose,
                                            float scale) const {
  PT_ASSIGN_OR_RETURN(const Vertices body, PoseZeroAdModel(body_, pose));
  Mesh mesh;
  mesh.V.resize(num_vertices_, 3);
  mesh.V.topRows(body.rows()) = body;
  Eigen::Index row = body.rows();
  for (const Prop& prop : props_) {
    PT_ASSIGN_OR_RETURN(const BoneState state, PropPointState(body_, prop.point, pose));
    for (Eigen::Index v = 0; v < prop.V.rows(); ++v, ++row) {
      mesh.V.row(row) = state.Apply(prop.V.row(v).transpose()).transpose();
    }
  }
  mesh.V *= scale;
  MirrorZeroAdToRightHanded(&mesh.V);
  mesh.F = faces_;
  return mesh;
}

}  // namespace posetransfer::pipeline
