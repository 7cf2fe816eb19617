#include "client/pose_sources.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <system_error>

#include "absl/strings/str_cat.h"
#include "client/input_mesh.h"
#include "pipeline/codec/mesh_file.h"

namespace posetransfer::client {

absl::StatusOr<std::vector<PoseSource>> ExpandPoseSources(const std::vector<std::string>& args,
                                                          double fps, PoseReader& reader) {
  if (!(fps > 0 && fps <= 1000)) return absl::InvalidArgumentError("--fps must be in (0, 1000]");
  std::vector<PoseSource> poses;
  for (const std::string& arg : args) {
    std::error_code error;
    const std::filesystem::file_status status = std::filesystem::status(arg, error);
    if (error || !std::filesystem::exists(status)) {
      return absl::NotFoundError(absl::StrCat(arg, ": no such file or folder"));
    }
    if (std::filesystem::is_directory(status)) {
      std::vector<std::string> files;
      for (const auto& entry : std::filesystem::directory_iterator(arg, error)) {
        if (entry.is_regular_file() && pipeline::MeshFormatFromPath(entry.path().string()).ok()) {
          files.push_back(entry.path().string());
        }
      }
      if (error) return absl::NotFoundError(absl::StrCat(arg, ": ", error.message()));
      if (files.empty()) return absl::InvalidArgumentError(absl::StrCat(arg, ": the folder has no mesh files"));
      std::sort(files.begin(), files.end());
      for (std::string& f : files) poses.push_back({std::move(f)});
      continue;
    }
    if (pipeline::IsGltfPath(arg)) {
      absl::StatusOr<const pipeline::GltfScene*> scene = reader.Scene(arg);
      if (!scene.ok()) return scene.status();
      if ((*scene)->num_animations() > 0) {
        const double duration = (*scene)->AnimationDuration(0);
        const int frames = static_cast<int>(std::floor(duration * fps + 1e-6)) + 1;
        for (int f = 0; f < frames; ++f) poses.push_back({arg, true, f / fps});
        continue;
      }
    }
    poses.push_back({arg});
  }
  return poses;
}

absl::StatusOr<const pipeline::GltfScene*> PoseReader::Scene(const std::string& path) {
  auto it = scenes_.find(path);
  if (it == scenes_.end()) {
    absl::StatusOr<pipeline::GltfScene> scene = pipeline::GltfScene::Read(path);
    if (!scene.ok()) return scene.status();
    it = scenes_.emplace(path, *std::move(scene)).first;
  }
  return &it->second;
}

absl::StatusOr<pipeline::Mesh> PoseReader::Read(const PoseSource& pose) {
  if (!pose.animated) {
    absl::StatusOr<InputMesh> in = ReadInputMesh(pose.path);
    if (!in.ok()) return in.status();
    return std::move(in->mesh);
  }
  absl::StatusOr<const pipeline::GltfScene*> scene = Scene(pose.path);
  if (!scene.ok()) return scene.status();
  absl::StatusOr<pipeline::Mesh> mesh = (*scene)->Posed(0, pose.seconds);
  if (!mesh.ok()) {
    return absl::Status(mesh.status().code(), absl::StrCat(pose.path, ": ", mesh.status().message()));
  }
  return mesh;
}

}  // namespace posetransfer::client
