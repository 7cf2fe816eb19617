#include "pipeline/geometry/surface_samples.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

#include <Eigen/Geometry>

namespace posetransfer::pipeline {

namespace {

bool LexLess(const Eigen::RowVector3f& a, const Eigen::RowVector3f& b) {
  return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
}

}  // namespace

std::vector<SurfacePoint> SampleSurface(const Mesh& mesh, int64_t count, uint64_t seed) {
  const int64_t f = mesh.num_faces();
  // Triangles by centroid and each triangle's corners by position: the samples depend on
  // the geometry only, not on how a file (or a Draco encoder) ordered faces and corners.
  struct Triangle {
    int32_t face;
    std::array<int, 3> corner;  // slots of F's row, sorted by the corners' positions
    Eigen::RowVector3f centroid;
  };
  std::vector<Triangle> triangles(static_cast<size_t>(f));
  for (int64_t i = 0; i < f; ++i) {
    Triangle& t = triangles[static_cast<size_t>(i)];
    t.face = static_cast<int32_t>(i);
    t.corner = {0, 1, 2};
    std::sort(t.corner.begin(), t.corner.end(),
              [&](int a, int b) { return LexLess(mesh.V.row(mesh.F(i, a)), mesh.V.row(mesh.F(i, b))); });
    // Summed in sorted order: the same rounding whatever the corners' order.
    t.centroid = (mesh.V.row(mesh.F(i, t.corner[0])) + mesh.V.row(mesh.F(i, t.corner[1])) +
                  mesh.V.row(mesh.F(i, t.corner[2]))) / 3;
  }
  std::stable_sort(triangles.begin(), triangles.end(),
                   [](const Triangle& a, const Triangle& b) { return LexLess(a.centroid, b.centroid); });
  std::vector<double> cumulative(static_cast<size_t>(f));
  double total = 0;
  for (size_t i = 0; i < triangles.size(); ++i) {
    const Triangle& t = triangles[i];
    const Eigen::Vector3d a = mesh.V.row(mesh.F(t.face, t.corner[0])).cast<double>();
    const Eigen::Vector3d b = mesh.V.row(mesh.F(t.face, t.corner[1])).cast<double>();
    const Eigen::Vector3d c = mesh.V.row(mesh.F(t.face, t.corner[2])).cast<double>();
    total += 0.5 * (b - a).cross(c - a).norm();
    cumulative[i] = total;
  }
  std::vector<SurfacePoint> out;
  if (!(total > 0) || count <= 0) return out;
  std::mt19937_64 rng(seed);
  auto uniform = [&rng] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  out.reserve(static_cast<size_t>(count));
  for (int64_t i = 0; i < count; ++i) {
    const double quantile = (static_cast<double>(i) + uniform()) / static_cast<double>(count) * total;
    const size_t k = std::min<size_t>(
        triangles.size() - 1,
        std::upper_bound(cumulative.begin(), cumulative.end(), quantile) - cumulative.begin());
    const Triangle& t = triangles[k];
    // Uniform on the triangle: sorted-corner weights (1 - s, s (1 - r), s r), s = sqrt(u).
    const double s = std::sqrt(uniform()), r = uniform();
    float w[3];
    w[t.corner[0]] = static_cast<float>(1 - s);
    w[t.corner[1]] = static_cast<float>(s * (1 - r));
    w[t.corner[2]] = static_cast<float>(s * r);
    out.push_back({t.face, w[1], w[2]});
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
