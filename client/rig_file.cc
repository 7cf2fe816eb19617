#include "client/rig_file.h"

#include <cmath>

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

}  // namespace

absl::StatusOr<RigFile> ReadRigFile(const std::string& path) {
  absl::StatusOr<std::string> text = pipeline::ReadFileBytes(path, kMaxRigFileBytes);
  if (!text.ok()) return text.status();
  const nlohmann::json doc = nlohmann::json::parse(*text, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) return Bad(path, "not JSON");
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
