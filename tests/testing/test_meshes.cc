#include "tests/testing/test_meshes.h"

#include <algorithm>
#include <map>
#include <numeric>
#include <random>
#include <utility>
#include <vector>

namespace posetransfer::testing {

using pipeline::Faces;
using pipeline::Mesh;
using pipeline::Vertices;

Mesh Icosphere(int subdivisions) {
  const float t = (1.0f + std::sqrt(5.0f)) / 2.0f;
  std::vector<Eigen::Vector3f> v = {{-1, t, 0}, {1, t, 0},   {-1, -t, 0}, {1, -t, 0},
                                    {0, -1, t}, {0, 1, t},   {0, -1, -t}, {0, 1, -t},
                                    {t, 0, -1}, {t, 0, 1},   {-t, 0, -1}, {-t, 0, 1}};
  std::vector<Eigen::Vector3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10},
                                    {0, 10, 11}, {1, 5, 9}, {5, 11, 4},  {11, 10, 2},
                                    {10, 7, 6}, {7, 1, 8},  {3, 9, 4},   {3, 4, 2},
                                    {3, 2, 6},  {3, 6, 8},  {3, 8, 9},   {4, 9, 5},
                                    {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (auto& p : v) p.normalize();
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> midpoint;
    auto mid = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      midpoint[key] = static_cast<int>(v.size()) - 1;
      return static_cast<int>(v.size()) - 1;
    };
    std::vector<Eigen::Vector3i> next;
    for (const auto& tri : f) {
      const int ab = mid(tri[0], tri[1]), bc = mid(tri[1], tri[2]), ca = mid(tri[2], tri[0]);
      next.push_back({tri[0], ab, ca});
      next.push_back({tri[1], bc, ab});
      next.push_back({tri[2], ca, bc});
      next.push_back({ab, bc, ca});
    }
    f = std::move(next);
  }
  Mesh mesh;
  mesh.V.resize(static_cast<Eigen::Index>(v.size()), 3);
  for (size_t i = 0; i < v.size(); ++i) mesh.V.row(static_cast<Eigen::Index>(i)) = v[i];
  mesh.F.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (size_t i = 0; i < f.size(); ++i) mesh.F.row(static_cast<Eigen::Index>(i)) = f[i];
  return mesh;
}

Mesh Shuffled(const Mesh& mesh, uint32_t seed) {
  std::vector<int32_t> order(static_cast<size_t>(mesh.num_vertices()));
  std::iota(order.begin(), order.end(), 0);
  std::mt19937 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);
  std::vector<int32_t> where(order.size());
  Mesh out;
  out.V.resize(mesh.num_vertices(), 3);
  for (size_t i = 0; i < order.size(); ++i) {
    out.V.row(static_cast<Eigen::Index>(i)) = mesh.V.row(order[i]);
    where[order[i]] = static_cast<int32_t>(i);
  }
  out.F = mesh.F;
  for (Eigen::Index f = 0; f < out.F.rows(); ++f) {
    for (int c = 0; c < 3; ++c) out.F(f, c) = where[mesh.F(f, c)];
  }
  return out;
}

std::string RealDevPath(const std::string& file) {
  return std::string(POSETRANSFER_SOURCE_DIR) + "/../shared/data/real-dev/" + file;
}

}  // namespace posetransfer::testing
