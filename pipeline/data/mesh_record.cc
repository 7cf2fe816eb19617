#include "pipeline/data/mesh_record.h"

#include <cstdio>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "pipeline/codec/mesh_file.h"
#include "pipeline/common/file_io.h"
#include "pipeline/common/status_macros.h"

namespace posetransfer::pipeline {

absl::Status WriteMeshRecord(const std::string& base, const AttributedMesh& mesh,
                             const MeshLabels& labels, const DracoEncodeOptions& options) {
  PT_RETURN_IF_ERROR(WriteMeshFile(base + ".drc", mesh, options));
  nlohmann::json j;
  j["identity"] = labels.identity;
  j["species"] = labels.species;
  j["tree"] = labels.tree;
  j["resolution"] = labels.resolution;
  j["pose"] = labels.pose;
  j["keypoints"] = nlohmann::json::array();
  for (Eigen::Index k = 0; k < labels.keypoints.rows(); ++k) {
    j["keypoints"].push_back(
        {labels.keypoints(k, 0), labels.keypoints(k, 1), labels.keypoints(k, 2)});
  }
  if (!labels.local_rotations.empty()) {
    j["local_rotations"] = nlohmann::json::array();
    for (const Eigen::Matrix3d& R : labels.local_rotations) {
      nlohmann::json row = nlohmann::json::array();
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) row.push_back(R(r, c));
      }
      j["local_rotations"].push_back(row);
    }
  }
  return WriteFileAtomically(base + ".json", j.dump());
}

absl::StatusOr<MeshLabels> ReadMeshLabels(const std::string& base) {
  const std::string path = base + ".json";
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot open ", path));
  MeshLabels labels;
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    labels.identity = j.at("identity").get<std::string>();
    labels.species = j.at("species").get<std::string>();
    labels.tree = j.at("tree").get<std::string>();
    labels.resolution = j.at("resolution").get<std::string>();
    labels.pose = j.at("pose").get<std::string>();
    const auto& kp = j.at("keypoints");
    labels.keypoints.resize(static_cast<Eigen::Index>(kp.size()), 3);
    for (size_t k = 0; k < kp.size(); ++k) {
      for (int c = 0; c < 3; ++c) labels.keypoints(k, c) = kp.at(k).at(c).get<double>();
    }
    if (j.contains("local_rotations")) {
      for (const auto& row : j.at("local_rotations")) {
        Eigen::Matrix3d R;
        for (int e = 0; e < 9; ++e) R(e / 3, e % 3) = row.at(e).get<double>();
        labels.local_rotations.push_back(R);
      }
    }
  } catch (const nlohmann::json::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": ", e.what()));
  }
  return labels;
}

}  // namespace posetransfer::pipeline
