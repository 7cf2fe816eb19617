#include "pipeline/render/rasterizer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <png.h>

#include <Eigen/Geometry>

#include "absl/strings/str_cat.h"

namespace posetransfer::pipeline {

void RenderMesh(const Mesh& mesh, const TileView& view, Image* image) {
  if (mesh.num_vertices() == 0) return;
  const float yaw = view.yaw_degrees * static_cast<float>(M_PI) / 180.0f;
  const float pitch = view.pitch_degrees * static_cast<float>(M_PI) / 180.0f;
  // World -> camera: turn the character by -yaw, then tilt; camera looks along -Z.
  const Eigen::Matrix3f R = (Eigen::AngleAxisf(pitch, Eigen::Vector3f::UnitX()) *
                             Eigen::AngleAxisf(-yaw, Eigen::Vector3f::UnitY()))
                                .toRotationMatrix();
  const Eigen::MatrixXf P = mesh.V * R.transpose();  // camera coordinates, #V by 3
  const Eigen::RowVector3f lo = P.colwise().minCoeff(), hi = P.colwise().maxCoeff();
  const Eigen::RowVector3f center = 0.5f * (lo + hi);
  const float world_height =
      view.world_height > 0 ? view.world_height
                            : 1.08f * std::max({hi.y() - lo.y(),
                                                (hi.x() - lo.x()) * view.height / view.width,
                                                1e-6f});
  const float pixels_per_unit = view.height / world_height;
  std::vector<float> depth(static_cast<size_t>(view.width) * view.height,
                           -std::numeric_limits<float>::infinity());
  const Eigen::Vector3f light = Eigen::Vector3f(0.3f, 0.5f, 1.0f).normalized();

  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    Eigen::Vector3f s[3];
    Eigen::Vector3f c[3];
    for (int k = 0; k < 3; ++k) {
      c[k] = P.row(mesh.F(f, k)).transpose();
      s[k] = Eigen::Vector3f((c[k].x() - center.x()) * pixels_per_unit + view.width / 2.0f,
                             (center.y() - c[k].y()) * pixels_per_unit + view.height / 2.0f,
                             c[k].z());
    }
    Eigen::Vector3f n = (c[1] - c[0]).cross(c[2] - c[0]);
    if (n.norm() <= 0) continue;
    n.normalize();
    // Two-sided lighting so open or flipped parts are still visible.
    const float shade = 0.25f + 0.75f * std::abs(n.dot(light));
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({s[0].x(), s[1].x(), s[2].x()}))));
    const int x1 = std::min(view.width - 1, static_cast<int>(std::ceil(std::max({s[0].x(), s[1].x(), s[2].x()}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({s[0].y(), s[1].y(), s[2].y()}))));
    const int y1 = std::min(view.height - 1, static_cast<int>(std::ceil(std::max({s[0].y(), s[1].y(), s[2].y()}))));
    const float area = (s[1].x() - s[0].x()) * (s[2].y() - s[0].y()) -
                       (s[2].x() - s[0].x()) * (s[1].y() - s[0].y());
    if (std::abs(area) < 1e-12f) continue;
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        const float px = x + 0.5f, py = y + 0.5f;
        const float w0 = ((s[1].x() - px) * (s[2].y() - py) - (s[2].x() - px) * (s[1].y() - py)) / area;
        const float w1 = ((s[2].x() - px) * (s[0].y() - py) - (s[0].x() - px) * (s[2].y() - py)) / area;
        const float w2 = 1.0f - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const float z = w0 * s[0].z() + w1 * s[1].z() + w2 * s[2].z();
        float& d = depth[static_cast<size_t>(y) * view.width + x];
        if (z <= d) continue;
        d = z;
        const int ix = view.x + x, iy = view.y + y;
        if (ix < 0 || iy < 0 || ix >= image->width || iy >= image->height) continue;
        uint8_t* out = &image->rgb[(static_cast<size_t>(iy) * image->width + ix) * 3];
        for (int ch = 0; ch < 3; ++ch) {
          out[ch] = static_cast<uint8_t>(std::clamp(255.0f * view.color[ch] * shade, 0.0f, 255.0f));
        }
      }
    }
  }
}

absl::Status WritePng(const Image& image, const std::string& path) {
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) return absl::InternalError(absl::StrCat("cannot write ", path));
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (png == nullptr || info == nullptr || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    std::fclose(file);
    return absl::InternalError(absl::StrCat("PNG encoding of ", path, " failed"));
  }
  png_init_io(png, file);
  png_set_IHDR(png, info, image.width, image.height, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < image.height; ++y) {
    png_write_row(png, const_cast<png_bytep>(&image.rgb[static_cast<size_t>(y) * image.width * 3]));
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return std::fclose(file) == 0 ? absl::OkStatus()
                                : absl::InternalError(absl::StrCat("cannot close ", path));
}

}  // namespace posetransfer::pipeline
