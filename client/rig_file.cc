#include "client/rig_file.h"

#include <cmath>
#include <optional>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "pipeline/common/file_io.h"

namespace posetransfer::client {
namespace {

// Rig files of characters up to a few hundred thousand vertices.
constexpr int64_t kMaxRigFileBytes = int64_t{512} << 20;

absl::Status Bad(const std::string& path, const std::string& what) {
  return absl::InvalidArgumentError(absl::StrCat(path, ": ", what));
}

bool IsFiniteNumber(const nlohmann::json& v) {
  return v.is_number() && std::isfinite(v.get<double>());
}

// The JSON document at `path` (at most `max_bytes`); InvalidArgument when it is not JSON.
absl::StatusOr<nlohmann::json> ReadJson(const std::string& path, int64_t max_bytes) {
  absl::StatusOr<std::string> text = pipeline::ReadFileBytes(path, max_bytes);
  if (!text.ok()) return text.status();
  nlohmann::json doc = nlohmann::json::parse(*text, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) return Bad(path, "not JSON");
  return doc;
}

}  // namespace

absl::StatusOr<RigFile> ReadRigFile(const std::string& path) {
  absl::StatusOr<nlohmann::json> read = ReadJson(path, kMaxRigFileBytes);
  if (!read.ok()) {
    if (!absl::IsInvalidArgument(read.status())) return read.status();
    return absl::InvalidArgumentError(
        absl::StrCat(read.status().message(), " (a rig is a JSON rig file or a skinned .glb / .gltf)"));
  }
  const nlohmann::json& doc = *read;
  if (!doc.is_object()) return Bad(path, "a rig file is a JSON object with \"joints\" and/or \"weights\"");
  for (const auto& [key, value] : doc.items()) {
    if (key != "joints" && key != "weights") {
      return Bad(path, absl::StrCat("unknown key \"", key, "\" (a rig has \"joints\" and \"weights\")"));
    }
  }
  RigFile rig;
  if (doc.contains("joints")) {
    const nlohmann::json& joints = doc["joints"];
    if (!joints.is_object() || joints.empty()) {
      return Bad(path, "\"joints\" must be an object of joint name -> [x, y, z]");
    }
    rig.joints.resize(static_cast<Eigen::Index>(joints.size()), 3);
    for (const auto& [name, xyz] : joints.items()) {
      if (!xyz.is_array() || xyz.size() != 3 || !IsFiniteNumber(xyz[0]) ||
          !IsFiniteNumber(xyz[1]) || !IsFiniteNumber(xyz[2])) {
        return Bad(path, absl::StrCat("joint \"", name, "\" must be [x, y, z] (3 finite numbers)"));
      }
      const Eigen::Index j = static_cast<Eigen::Index>(rig.joint_names.size());
      for (int c = 0; c < 3; ++c) rig.joints(j, c) = xyz[c].get<float>();
      rig.joint_names.push_back(name);
    }
  }
  if (doc.contains("weights")) {
    const nlohmann::json& weights = doc["weights"];
    if (!weights.is_object() || weights.empty()) {
      return Bad(path, "\"weights\" must be an object of joint name -> [one weight per vertex]");
    }
    const size_t vertices = weights.begin()->is_array() ? weights.begin()->size() : 0;
    if (vertices == 0) return Bad(path, "\"weights\" must hold one weight per vertex for each joint");
    rig.weights.resize(static_cast<Eigen::Index>(vertices), static_cast<Eigen::Index>(weights.size()));
    for (const auto& [name, column] : weights.items()) {
      if (!column.is_array() || column.size() != vertices) {
        return Bad(path, absl::StrCat("\"", name, "\" has ", column.is_array() ? column.size() : 0,
                                      " weights, but \"", weights.begin().key(), "\" has ",
                                      vertices, " (one per vertex each)"));
      }
      const Eigen::Index k = static_cast<Eigen::Index>(rig.weight_names.size());
      for (size_t v = 0; v < vertices; ++v) {
        if (!IsFiniteNumber(column[v])) {
          return Bad(path, absl::StrCat("weight ", v, " of \"", name, "\" is not a finite number"));
        }
        rig.weights(static_cast<Eigen::Index>(v), k) = column[v].get<float>();
      }
      rig.weight_names.push_back(name);
    }
  }
  if (rig.joint_names.empty() && rig.weight_names.empty()) {
    return Bad(path, "neither \"joints\" nor \"weights\"");
  }
  return rig;
}

absl::StatusOr<JointMap> ReadJointMap(const std::string& path) {
  absl::StatusOr<nlohmann::json> read = ReadJson(path, 1 << 20);
  if (!read.ok() && !absl::IsInvalidArgument(read.status())) return read.status();
  if (!read.ok() || !read->is_object() || read->empty()) {
    return Bad(path, "a joint map is a JSON object of bone name -> joint name");
  }
  JointMap map;
  std::map<std::string, std::string> bone_of;
  for (const auto& [bone, joint] : read->items()) {
    if (!joint.is_string()) return Bad(path, absl::StrCat("bone \"", bone, "\" must map to a joint name"));
    const std::string name = joint.get<std::string>();
    if (const auto [it, added] = bone_of.emplace(name, bone); !added) {
      return Bad(path, absl::StrCat("joint \"", name, "\" is given to two bones, \"", it->second,
                                    "\" and \"", bone, "\""));
    }
    map[bone] = name;
  }
  return map;
}

absl::StatusOr<RigFile> RigFileFromSkin(const pipeline::GltfRig& skin, const JointMap* map) {
  const int bones = static_cast<int>(skin.joint_names.size());
  // Each named bone's column in the rig (-1 for the others).
  std::vector<int> column(bones, -1);
  RigFile rig;
  for (int b = 0; b < bones; ++b) {
    std::string name = skin.joint_names[b];
    if (map) {
      const auto it = map->find(name);
      if (it == map->end()) continue;
      name = it->second;
    }
    column[b] = static_cast<int>(rig.joint_names.size());
    rig.joint_names.push_back(name);
  }
  if (rig.joint_names.empty()) {
    return absl::InvalidArgumentError("the joint map names none of the skin's bones");
  }
  rig.weight_names = rig.joint_names;
  rig.joints.resize(static_cast<Eigen::Index>(rig.joint_names.size()), 3);
  for (int b = 0; b < bones; ++b) {
    if (column[b] >= 0) rig.joints.row(column[b]) = skin.joints.row(b);
  }
  rig.weights = pipeline::AttributeValues::Zero(skin.weights.rows(),
                                                static_cast<Eigen::Index>(rig.joint_names.size()));
  // Each bone's weights go to its own column, else to its nearest named ancestor's.
  for (int b = 0; b < bones; ++b) {
    int named = b;
    for (int steps = 0; named >= 0 && column[named] < 0 && steps <= bones; ++steps) {
      named = skin.parents[named];
    }
    const bool weighted = (skin.weights.col(b).array() > 0).any();
    if (named < 0 || column[named] < 0) {
      if (!weighted) continue;
      return absl::InvalidArgumentError(absl::StrCat(
          "bone \"", skin.joint_names[b], "\" holds weights but neither it nor any bone above it "
          "is in the joint map"));
    }
    rig.weights.col(column[named]) += skin.weights.col(b);
  }
  return rig;
}

absl::StatusOr<RigFile> ReadRig(const std::string& path, const std::string& joint_map_path) {
  if (!pipeline::IsGltfPath(path)) {
    if (!joint_map_path.empty()) {
      return Bad(path, "a joint map renames a glTF file's bones; a rig file names the model's joints");
    }
    return ReadRigFile(path);
  }
  absl::StatusOr<pipeline::GltfScene> scene = pipeline::GltfScene::Read(path);
  if (!scene.ok()) return scene.status();
  absl::StatusOr<pipeline::GltfRig> skin = scene->Skin();
  if (!skin.ok()) return Bad(path, std::string(skin.status().message()));
  std::optional<JointMap> map;
  if (!joint_map_path.empty()) {
    absl::StatusOr<JointMap> read = ReadJointMap(joint_map_path);
    if (!read.ok()) return read.status();
    map = *std::move(read);
  }
  absl::StatusOr<RigFile> rig = RigFileFromSkin(*skin, map ? &*map : nullptr);
  if (!rig.ok()) return Bad(path, std::string(rig.status().message()));
  return rig;
}

absl::Status WriteRigFile(const std::string& path, const RigFile& rig) {
  if (static_cast<Eigen::Index>(rig.joint_names.size()) != rig.joints.rows() ||
      static_cast<Eigen::Index>(rig.weight_names.size()) != rig.weights.cols()) {
    return absl::InvalidArgumentError("rig: the names do not match the joints or weights");
  }
  nlohmann::ordered_json doc = nlohmann::ordered_json::object();
  if (!rig.joint_names.empty()) {
    nlohmann::ordered_json& joints = doc["joints"];
    for (size_t j = 0; j < rig.joint_names.size(); ++j) {
      const Eigen::Index r = static_cast<Eigen::Index>(j);
      joints[rig.joint_names[j]] = {rig.joints(r, 0), rig.joints(r, 1), rig.joints(r, 2)};
    }
  }
  if (!rig.weight_names.empty()) {
    nlohmann::ordered_json& weights = doc["weights"];
    for (size_t k = 0; k < rig.weight_names.size(); ++k) {
      nlohmann::ordered_json column = nlohmann::ordered_json::array();
      for (Eigen::Index v = 0; v < rig.weights.rows(); ++v) {
        column.push_back(rig.weights(v, static_cast<Eigen::Index>(k)));
      }
      weights[rig.weight_names[k]] = std::move(column);
    }
  }
  return pipeline::WriteFileAtomically(path, doc.dump() + "\n");
}

}  // namespace posetransfer::client
