#include "pipeline/eval/pair_list.h"

#include <fstream>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"

namespace posetransfer::pipeline {

absl::StatusOr<std::vector<PairEntry>> ReadPairList(const std::string& root,
                                                    const std::string& name) {
  const std::string path = absl::StrCat(root, "/test/", name, ".json");
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(absl::StrCat("no pair list ", path));
  std::vector<PairEntry> pairs;
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    for (const auto& p : j.at("pairs")) {
      PairEntry e;
      e.source = absl::StrCat(root, "/", p.at("source").get<std::string>());
      e.target = absl::StrCat(root, "/", p.at("target").get<std::string>());
      e.truth = absl::StrCat(root, "/", p.at("truth").get<std::string>());
      e.source_identity = p.at("source_identity").get<std::string>();
      e.target_identity = p.at("target_identity").get<std::string>();
      e.source_resolution = p.at("source_resolution").get<std::string>();
      e.target_resolution = p.at("target_resolution").get<std::string>();
      e.tree = p.at("tree").get<std::string>();
      pairs.push_back(std::move(e));
    }
  } catch (const nlohmann::json::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": ", e.what()));
  }
  return pairs;
}

std::string IdentityRestMeshPath(const std::string& root, const std::string& id,
                                 const std::string& resolution) {
  return absl::StrCat(root, "/identities/", id, "_", resolution, ".drc");
}

}  // namespace posetransfer::pipeline
