#include "pipeline/model/model_repository.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <sstream>

#include <nlohmann/json.hpp>
#include <torch/serialize.h>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "pipeline/common/file_io.h"
#include "pipeline/common/sha256.h"
#include "pipeline/common/status_macros.h"
#include "pipeline/skeleton/standard_trees.h"

namespace posetransfer::pipeline {
namespace {

namespace fs = std::filesystem;

constexpr int kFormatVersion = 1;
constexpr int64_t kMaxModelBytes = int64_t{256} << 20;

absl::Status Fsync(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) return absl::InternalError(absl::StrCat("cannot open ", path, " to sync"));
  const int rc = ::fsync(fd);
  ::close(fd);
  return rc == 0 ? absl::OkStatus() : absl::InternalError(absl::StrCat("fsync ", path));
}

}  // namespace

int64_t HighestModelVersion(const std::string& root, const std::string& name) {
  int64_t highest = 0;
  std::error_code error;
  for (fs::directory_iterator it(fs::path(root) / name, error), end; !error && it != end;
       it.increment(error)) {
    int64_t v = 0;
    if (it->is_directory(error) && absl::SimpleAtoi(it->path().filename().string(), &v)) {
      highest = std::max(highest, v);
    }
  }
  return highest;
}

absl::StatusOr<PublishedModel> PublishModelVersion(const std::string& root,
                                                   const std::string& name,
                                                   PoseTransferNet& net,
                                                   const std::string& training_json,
                                                   const std::string& metrics_json) {
  const fs::path base = fs::path(root) / name;
  std::error_code error;
  fs::create_directories(base, error);
  if (error) return absl::PermissionDeniedError(absl::StrCat("cannot create ", base.string()));
  const int64_t version = HighestModelVersion(root, name) + 1;
  const fs::path temporary = base / absl::StrCat(".tmp-", version, "-", ::getpid());
  fs::remove_all(temporary, error);
  fs::create_directories(temporary, error);
  if (error) return absl::PermissionDeniedError(absl::StrCat("cannot create ", temporary.string()));

  std::ostringstream weights;
  try {
    torch::save(net, weights);
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("cannot serialise the model: ", e.what()));
  }
  const std::string model_bytes = weights.str();
  const std::string model_path = (temporary / "model.pt").string();
  PT_RETURN_IF_ERROR(WriteFileAtomically(model_path, model_bytes));
  PT_RETURN_IF_ERROR(Fsync(model_path));

  nlohmann::json manifest;
  manifest["format_version"] = kFormatVersion;
  manifest["name"] = name;
  manifest["version"] = version;
  manifest["tree"] = net->tree().name();
  manifest["joints"] = net->tree().joint_names();
  manifest["network"] = {{"local_width", net->options().local_width},
                         {"global_width", net->options().global_width},
                         {"hidden_width", net->options().hidden_width},
                         {"keypoint_neighbours", net->options().keypoint_neighbours},
                         {"facing_points", net->options().facing_points},
                         {"facing_neighbours", net->options().facing_neighbours},
                         {"surface_samples", net->options().surface_samples},
                         {"keypoint_refinement", net->options().keypoint_refinement},
                         {"keypoint_context_layers", net->options().keypoint_context_layers},
                         {"facing_check", net->options().facing_check},
                         {"keypoint_crops", net->options().keypoint_crops}};
  manifest["training"] = nlohmann::json::parse(training_json.empty() ? "{}" : training_json);
  manifest["metrics"] = nlohmann::json::parse(metrics_json.empty() ? "{}" : metrics_json);
  manifest["files"] = {{"model.pt", {{"sha256", Sha256Hex(model_bytes)},
                                     {"bytes", model_bytes.size()}}}};
  const std::string manifest_path = (temporary / "manifest.json").string();
  PT_RETURN_IF_ERROR(WriteFileAtomically(manifest_path, manifest.dump(1)));
  PT_RETURN_IF_ERROR(Fsync(manifest_path));
  PT_RETURN_IF_ERROR(Fsync(temporary.string()));
  const fs::path final_dir = base / std::to_string(version);
  fs::rename(temporary, final_dir, error);
  if (error) {
    fs::remove_all(temporary, error);
    return absl::InternalError(absl::StrCat("cannot publish ", final_dir.string()));
  }
  PT_RETURN_IF_ERROR(Fsync(base.string()));
  return PublishedModel{final_dir.string(), version};
}

absl::StatusOr<LoadedModel> LoadModelVersion(const std::string& directory) {
  const std::string manifest_path = (fs::path(directory) / "manifest.json").string();
  PT_ASSIGN_OR_RETURN(const std::string manifest_text, ReadFileBytes(manifest_path, 1 << 20));
  LoadedModel loaded;
  loaded.manifest_json = manifest_text;
  nlohmann::json manifest;
  PoseTransferNetOptions options;
  try {
    manifest = nlohmann::json::parse(manifest_text);
    if (manifest.at("format_version").get<int>() != kFormatVersion) {
      return absl::InvalidArgumentError(absl::StrCat(manifest_path, ": unsupported format_version"));
    }
    loaded.tree = manifest.at("tree").get<std::string>();
    options.local_width = manifest.at("network").at("local_width").get<int>();
    options.global_width = manifest.at("network").at("global_width").get<int>();
    options.hidden_width = manifest.at("network").at("hidden_width").get<int>();
    // Absent from versions made before the detector had its own edge encoder.
    options.keypoint_neighbours = manifest.at("network").value("keypoint_neighbours", 0);
    options.facing_points = manifest.at("network").value("facing_points", 256);
    options.facing_neighbours = manifest.at("network").value("facing_neighbours", 8);
    options.surface_samples = manifest.at("network").value("surface_samples", 0);
    options.keypoint_refinement = manifest.at("network").value("keypoint_refinement", false);
    options.keypoint_context_layers = manifest.at("network").value("keypoint_context_layers", 0);
    options.facing_check = manifest.at("network").value("facing_check", false);
    options.keypoint_crops = manifest.at("network").value("keypoint_crops", false);
    if (const absl::Status s = options.Validate(); !s.ok()) {
      return absl::InvalidArgumentError(absl::StrCat(manifest_path, ": ", s.message()));
    }
    for (const auto& [file, info] : manifest.at("files").items()) {
      const std::string path = (fs::path(directory) / file).string();
      PT_ASSIGN_OR_RETURN(const std::string bytes, ReadFileBytes(path, kMaxModelBytes));
      if (bytes.size() != info.at("bytes").get<size_t>() ||
          Sha256Hex(bytes) != info.at("sha256").get<std::string>()) {
        return absl::DataLossError(absl::StrCat(path, " does not match its manifest checksum"));
      }
    }
  } catch (const nlohmann::json::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat(manifest_path, ": ", e.what()));
  }
  PT_ASSIGN_OR_RETURN(const KinematicTree* tree, StandardTree(loaded.tree));
  loaded.net = PoseTransferNet(*tree, options);
  try {
    torch::load(loaded.net, (fs::path(directory) / "model.pt").string());
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(
        absl::StrCat(directory, ": cannot load model.pt: ", e.what()));
  }
  for (const auto& p : loaded.net->parameters()) {
    if (!at::isfinite(p).all().item<bool>()) {
      return absl::InvalidArgumentError(absl::StrCat(directory, ": non-finite weights"));
    }
  }
  loaded.net->eval();
  return loaded;
}

}  // namespace posetransfer::pipeline
