#include "client/result_writer.h"

#include <algorithm>

#include "pipeline/codec/mesh_file.h"
#include "pipeline/render/rasterizer.h"

namespace posetransfer::client {

absl::Status CheckOutputPath(const std::string& path) {
  return pipeline::MeshFormatFromPath(path).status();
}

absl::Status WriteResultMesh(const std::string& path, const InputMesh& source,
                             const pipeline::Vertices& V, const pipeline::GltfRig* rig,
                             pipeline::UpAxis up) {
  if (V.rows() != source.mesh.num_vertices()) {
    return absl::InternalError("the result does not match the source mesh");
  }
  pipeline::Mesh result{V, source.mesh.F};
  if (pipeline::IsGltfPath(path)) {
    if (source.scene.has_value()) return source.scene->WriteWithVertices(path, V);
    return pipeline::WriteGltf(path, result, rig, pipeline::UpAxisToYUp(up).cast<float>());
  }
  return pipeline::WriteMeshFile(path, pipeline::AttributedMesh{std::move(result), {}});
}

absl::Status WritePreview(const std::string& path, const std::vector<pipeline::Mesh>& meshes,
                          pipeline::UpAxis up) {
  const Eigen::Matrix3f to_y = pipeline::UpAxisToYUp(up).cast<float>();
  constexpr int kTile = 360;
  pipeline::Image image(kTile * static_cast<int>(meshes.size()), kTile * 4 / 3);
  float height = 0;
  std::vector<pipeline::Mesh> upright = meshes;
  for (pipeline::Mesh& m : upright) {
    m.V = m.V * to_y.transpose();
    height = std::max(height, m.V.col(1).maxCoeff() - m.V.col(1).minCoeff());
  }
  const Eigen::Vector3f colors[] = {{0.55f, 0.65f, 0.85f}, {0.9f, 0.6f, 0.4f}, {0.5f, 0.8f, 0.5f}};
  for (size_t i = 0; i < upright.size(); ++i) {
    pipeline::TileView view;
    view.x = static_cast<int>(i) * kTile;
    view.width = kTile;
    view.height = image.height;
    view.color = colors[i % 3];
    view.world_height = 1.1f * height;
    pipeline::RenderMesh(upright[i], view, &image);
  }
  return pipeline::WritePng(image, path);
}

}  // namespace posetransfer::client
