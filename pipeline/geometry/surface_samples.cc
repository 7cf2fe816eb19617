#include "pipeline/geometry/surface_samples.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/Geometry>

namespace posetransfer::pipeline {

std::vector<SurfacePoint> SampleSurface(const Mesh& mesh, int64_t count, uint64_t seed) {
  const int64_t f = mesh.num_faces();
  std::vector<double> cumulative(static_cast<size_t>(f));
  double total = 0;
  for (int64_t i = 0; i < f; ++i) {
    const Eigen::Vector3d a = mesh.V.row(mesh.F(i, 0)).cast<double>();
    const Eigen::Vector3d b = mesh.V.row(mesh.F(i, 1)).cast<double>();
    const Eigen::Vector3d c = mesh.V.row(mesh.F(i, 2)).cast<double>();
    total += 0.5 * (b - a).cross(c - a).norm();
    cumulative[static_cast<size_t>(i)] = total;
  }
  std::vector<SurfacePoint> out;
  if (!(total > 0) || count <= 0) return out;
  std::mt19937_64 rng(seed);
  auto uniform = [&rng] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  out.reserve(static_cast<size_t>(count));
  for (int64_t i = 0; i < count; ++i) {
    const double quantile = (static_cast<double>(i) + uniform()) / static_cast<double>(count) * total;
    const auto t = std::upper_bound(cumulative.begin(), cumulative.end(), quantile) - cumulative.begin();
    // Uniform on the triangle: corner weights (1 - s, s (1 - r), s r) with s = sqrt(u).
    const double s = std::sqrt(uniform()), r = uniform();
    out.push_back({static_cast<int32_t>(std::min<int64_t>(t, f - 1)), static_cast<float>(s * (1 - r)),
                   static_cast<float>(s * r)});
  }
  return out;
}

Vertices SurfacePositions(const Vertices& V, const Faces& F,
                          const std::vector<SurfacePoint>& points) {
  Vertices out(static_cast<int64_t>(points.size()), 3);
  for (size_t i = 0; i < points.size(); ++i) {
    const SurfacePoint& p = points[i];
    out.row(static_cast<int64_t>(i)) = (1 - p.b1 - p.b2) * V.row(F(p.face, 0)) +
                                       p.b1 * V.row(F(p.face, 1)) + p.b2 * V.row(F(p.face, 2));
  }
  return out;
}

Vertices SurfaceSamples(const Mesh& mesh, int64_t count) {
  const std::vector<SurfacePoint> points = SampleSurface(mesh, count, /*seed=*/0x5eed);
  return points.empty() ? mesh.V : SurfacePositions(mesh.V, mesh.F, points);
}

}  // namespace posetransfer::pipeline
