// A small CPU rasterizer for looking at meshes: orthographic, z-buffered, Lambert-shaded
// triangles into RGB tiles of an image, and PNG output (libpng).
#ifndef POSETRANSFER_PIPELINE_RENDER_RASTERIZER_H_
#define POSETRANSFER_PIPELINE_RENDER_RASTERIZER_H_

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "pipeline/geometry/mesh.h"

namespace posetransfer::pipeline {

/// 8-bit RGB image, rows top to bottom.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgb;  // width * height * 3

  Image(int w, int h, uint8_t background = 255)
      : width(w), height(h), rgb(static_cast<size_t>(w) * h * 3, background) {}
};

struct TileView {
  /// Tile rectangle in pixels.
  int x = 0, y = 0, width = 256, height = 256;
  /// Yaw of the camera about +Y in degrees (0 looks at the character's front, +Z).
  float yaw_degrees = 25.0f;
  /// Pitch in degrees (positive looks down on the character).
  float pitch_degrees = 10.0f;
  /// Base colour of the surface, 0..1.
  Eigen::Vector3f color = Eigen::Vector3f(0.55f, 0.65f, 0.85f);
  /// World units per tile height; 0 fits the mesh's bounding box.
  float world_height = 0.0f;
};

/// Draws `mesh` (metres, +Y up) into `view`'s tile of `image`, centred on its bounding box.
void RenderMesh(const Mesh& mesh, const TileView& view, Image* image);

/// Writes `image` as an 8-bit RGB PNG. Internal on I/O or encoder failure.
absl::Status WritePng(const Image& image, const std::string& path);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_RENDER_RASTERIZER_H_
