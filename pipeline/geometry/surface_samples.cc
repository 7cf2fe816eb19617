#include "pipeline/geometry/surface_samples.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <tuple>

#include <Eigen/Geometry>

namespace posetransfer::pipeline {
namespace {

using Vec3 = Eigen::Vector3d;

Vec3 Corner(const Vertices& V, const Faces& F, int64_t f, int c) {
  return V.row(F(f, c)).cast<double>();
}

// Where a triangle comes in the sampling order: values that a turn about +Y, a
// renumbering or a corner rotation leave alone (rounding aside), then (for exact ties
// only) the corners' coordinates in sorted order. Compared as they are, not
// binned: rounding then swaps only triangles next to each other in the order, which moves
// few points.
struct OrderKey {
  std::array<double, 5> shape;
  std::array<std::array<float, 3>, 3> corners;
  bool operator<(const OrderKey& o) const {
    return std::tie(shape, corners) < std::tie(o.shape, o.corners);
  }
};

// Index (0-2) of the corner opposite the longest side; of equally long ones, the corner
// with the smallest coordinates.
int StartCorner(const Vertices& V, const Faces& F, int64_t f) {
  int best = 0;
  double best_length = -1;
  for (int c = 0; c < 3; ++c) {
    const double length = (Corner(V, F, f, (c + 1) % 3) - Corner(V, F, f, (c + 2) % 3)).squaredNorm();
    const auto at = [&](int k) { return std::make_tuple(V(F(f, k), 0), V(F(f, k), 1), V(F(f, k), 2)); };
    if (length > best_length || (length == best_length && at(c) < at(best))) {
      best = c;
      best_length = length;
    }
  }
  return best;
}

}  // namespace

SurfaceOrder OrderSurface(const Vertices& V, const Faces& F) {
  const int64_t f = F.rows();
  struct FaceGeometry {
    double area, perimeter;
    Vec3 centre, normal;  // normal: unit, from the winding
  };
  std::vector<FaceGeometry> faces(static_cast<size_t>(f));
  double total = 0;
  Vec3 centroid = Vec3::Zero();
  for (int64_t i = 0; i < f; ++i) {
    const Vec3 a = Corner(V, F, i, 0), b = Corner(V, F, i, 1), c = Corner(V, F, i, 2);
    const Vec3 cross = (b - a).cross(c - a);
    FaceGeometry& g = faces[static_cast<size_t>(i)];
    g = {0.5 * cross.norm(), (b - a).norm() + (c - b).norm() + (a - c).norm(), (a + b + c) / 3,
         cross.normalized()};
    total += g.area;
    centroid += g.area * g.centre;
  }
  SurfaceOrder out;
  if (!(total > 0)) return out;
  centroid /= total;

  std::vector<int64_t>& order = out.faces;
  std::vector<OrderKey> keys(static_cast<size_t>(f));
  for (int64_t i = 0; i < f; ++i) {
    const FaceGeometry& g = faces[static_cast<size_t>(i)];
    if (!(g.area > 0)) continue;
    order.push_back(i);
    const Vec3 d = g.centre - centroid;
    const Vec3& n = g.normal;
    OrderKey& key = keys[static_cast<size_t>(i)];
    // Height; of triangles level with each other, the handed term (d x n) . Y (opposite
    // for a mirror image), then the distance from the vertical axis, d . n and size.
    key.shape = {d.y(), d.z() * n.x() - d.x() * n.z(), std::hypot(d.x(), d.z()), d.dot(n),
                 g.perimeter};
    for (int k = 0; k < 3; ++k) {
      for (int j = 0; j < 3; ++j) key.corners[k][j] = V(F(i, k), j);
    }
    std::sort(key.corners.begin(), key.corners.end());
  }
  std::sort(order.begin(), order.end(), [&keys](int64_t x, int64_t y) {
    return keys[static_cast<size_t>(x)] < keys[static_cast<size_t>(y)];
  });
  out.cumulative.resize(order.size());
  double sum = 0;
  for (size_t i = 0; i < order.size(); ++i) {
    sum += faces[static_cast<size_t>(order[i])].area;
    out.cumulative[i] = sum;
  }
  return out;
}

std::vector<SurfacePoint> SampleSurface(const Vertices& V, const Faces& F, int64_t count,
                                        uint64_t seed) {
  return SampleSurface(V, F, OrderSurface(V, F), count, seed);
}

std::vector<SurfacePoint> SampleSurface(const Vertices& V, const Faces& F,
                                        const SurfaceOrder& surface, int64_t count,
                                        uint64_t seed) {
  std::vector<SurfacePoint> out;
  const std::vector<int64_t>& order = surface.faces;
  if (order.empty() || count <= 0) return out;
  const double sum = surface.cumulative.back();
  const std::vector<double>& cumulative = surface.cumulative;

  std::mt19937_64 rng(seed);
  auto uniform = [&rng] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  out.reserve(static_cast<size_t>(count));
  for (int64_t i = 0; i < count; ++i) {
    const double quantile = (static_cast<double>(i) + uniform()) / static_cast<double>(count) * sum;
    const size_t slot = std::min<size_t>(
        std::upper_bound(cumulative.begin(), cumulative.end(), quantile) - cumulative.begin(),
        order.size() - 1);
    const int64_t face = order[slot];
    // Uniform on the triangle: weights (1 - s, s (1 - r), s r) of its start corner and the
    // two after it in winding order, with s = sqrt(u).
    const double s = std::sqrt(uniform()), r = uniform();
    std::array<double, 3> w;
    const int start = StartCorner(V, F, face);
    w[static_cast<size_t>(start)] = 1 - s;
    w[static_cast<size_t>((start + 1) % 3)] = s * (1 - r);
    w[static_cast<size_t>((start + 2) % 3)] = s * r;
    out.push_back({static_cast<int32_t>(face), static_cast<float>(w[1]), static_cast<float>(w[2])});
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

Vertices SurfaceSamples(const Vertices& V, const Faces& F, int64_t count, int reading) {
  return SurfaceSamples(V, F, OrderSurface(V, F), count, reading);
}

Vertices SurfaceSamples(const Vertices& V, const Faces& F, const SurfaceOrder& order,
                        int64_t count, int reading) {
  const std::vector<SurfacePoint> points =
      SampleSurface(V, F, order, count, /*seed=*/0x5eed + static_cast<uint64_t>(reading));
  return points.empty() ? V : SurfacePositions(V, F, points);
}

}  // namespace posetransfer::pipeline
