#include "pipeline/synth/isosurface.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <unordered_map>
#include <vector>

#include <meshoptimizer.h>

namespace posetransfer::pipeline::synth {

Mesh ExtractIsosurface(const std::function<double(const Eigen::Vector3d&)>& field,
                       const Eigen::AlignedBox3d& box, double spacing) {
  const Eigen::Vector3d size = box.sizes();
  const int64_t nx = static_cast<int64_t>(std::ceil(size.x() / spacing)) + 1;
  const int64_t ny = static_cast<int64_t>(std::ceil(size.y() / spacing)) + 1;
  const int64_t nz = static_cast<int64_t>(std::ceil(size.z() / spacing)) + 1;
  auto id = [&](int64_t x, int64_t y, int64_t z) { return (z * ny + y) * nx + x; };
  auto position = [&](int64_t g) {
    const int64_t x = g % nx, y = (g / nx) % ny, z = g / (nx * ny);
    return Eigen::Vector3d(box.min() + spacing * Eigen::Vector3d(x, y, z));
  };
  std::vector<float> value(static_cast<size_t>(nx * ny * nz));
  for (int64_t z = 0; z < nz; ++z) {
    for (int64_t y = 0; y < ny; ++y) {
      for (int64_t x = 0; x < nx; ++x) {
        float v = static_cast<float>(field(position(id(x, y, z))));
        // Keep the surface off grid points so no two edges share a vertex position.
        if (std::abs(v) < 1e-7f) v = 1e-7f;
        value[id(x, y, z)] = v;
      }
    }
  }

  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;
  std::unordered_map<uint64_t, int32_t> edge_vertex;
  const uint64_t num_points = static_cast<uint64_t>(nx * ny * nz);
  auto edge = [&](int64_t a, int64_t b) {
    if (a > b) std::swap(a, b);
    const uint64_t key = static_cast<uint64_t>(a) * num_points + static_cast<uint64_t>(b);
    auto [it, inserted] = edge_vertex.try_emplace(key, static_cast<int32_t>(vertices.size()));
    if (inserted) {
      const double va = value[a], vb = value[b];
      const double t = va / (va - vb);
      vertices.push_back((position(a) + t * (position(b) - position(a))).cast<float>());
    }
    return it->second;
  };
  auto emit = [&](int32_t i, int32_t j, int32_t k, const Eigen::Vector3d& outward) {
    const Eigen::Vector3f n = (vertices[j] - vertices[i]).cross(vertices[k] - vertices[i]);
    if (n.cast<double>().dot(outward) < 0) std::swap(j, k);
    triangles.emplace_back(i, j, k);
  };

  // Kuhn split: tetrahedra 0 -> e_i -> e_i + e_j -> 7 for every axis order (i, j).
  static constexpr int kTets[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7},
                                      {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};
  for (int64_t z = 0; z + 1 < nz; ++z) {
    for (int64_t y = 0; y + 1 < ny; ++y) {
      for (int64_t x = 0; x + 1 < nx; ++x) {
        int64_t corner[8];
        for (int c = 0; c < 8; ++c) corner[c] = id(x + (c & 1), y + ((c >> 1) & 1), z + (c >> 2));
        for (const auto& tet : kTets) {
          int64_t in[4], out[4];
          int num_in = 0, num_out = 0;
          for (int c : tet) {
            if (value[corner[c]] < 0) in[num_in++] = corner[c];
            else out[num_out++] = corner[c];
          }
          if (num_in == 0 || num_out == 0) continue;
          Eigen::Vector3d outward = Eigen::Vector3d::Zero();
          for (int i = 0; i < num_out; ++i) outward += position(out[i]) / num_out;
          for (int i = 0; i < num_in; ++i) outward -= position(in[i]) / num_in;
          if (num_in == 1) {
            emit(edge(in[0], out[0]), edge(in[0], out[1]), edge(in[0], out[2]), outward);
          } else if (num_in == 3) {
            emit(edge(out[0], in[0]), edge(out[0], in[1]), edge(out[0], in[2]), outward);
          } else {
            const int32_t a = edge(in[0], out[0]), b = edge(in[0], out[1]);
            const int32_t c = edge(in[1], out[1]), d = edge(in[1], out[0]);
            emit(a, b, c, outward);
            emit(a, c, d, outward);
          }
        }
      }
    }
  }
  Mesh mesh;
  mesh.V.resize(static_cast<Eigen::Index>(vertices.size()), 3);
  for (size_t i = 0; i < vertices.size(); ++i) mesh.V.row(static_cast<Eigen::Index>(i)) = vertices[i];
  mesh.F.resize(static_cast<Eigen::Index>(triangles.size()), 3);
  for (size_t i = 0; i < triangles.size(); ++i) mesh.F.row(static_cast<Eigen::Index>(i)) = triangles[i];
  return mesh;
}

Mesh SimplifyMesh(const Mesh& mesh, int64_t target_vertices, uint64_t seed) {
  std::vector<uint32_t> indices(mesh.F.data(), mesh.F.data() + mesh.F.size());
  if (mesh.num_vertices() > target_vertices) {
    // A closed triangle mesh has about twice as many faces as vertices.
    const size_t target_indices = static_cast<size_t>(target_vertices) * 2 * 3;
    std::vector<uint32_t> simplified(indices.size());
    const size_t count = meshopt_simplify(
        simplified.data(), indices.data(), indices.size(), mesh.V.data(),
        static_cast<size_t>(mesh.num_vertices()), sizeof(float) * 3, target_indices,
        /*target_error=*/1.0f, /*options=*/0, /*result_error=*/nullptr);
    simplified.resize(count);
    indices = std::move(simplified);
  }
  // Compact to the referenced vertices, in a seeded random order.
  std::vector<int32_t> remap(static_cast<size_t>(mesh.num_vertices()), -1);
  std::vector<int32_t> kept;
  for (uint32_t i : indices) {
    if (remap[i] < 0) {
      remap[i] = static_cast<int32_t>(kept.size());
      kept.push_back(static_cast<int32_t>(i));
    }
  }
  std::vector<int32_t> order(kept.size());
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);  // order[new] = compact index
  std::vector<int32_t> position_of(kept.size());
  for (size_t i = 0; i < order.size(); ++i) position_of[order[i]] = static_cast<int32_t>(i);
  Mesh out;
  out.V.resize(static_cast<Eigen::Index>(kept.size()), 3);
  for (size_t i = 0; i < order.size(); ++i) {
    out.V.row(static_cast<Eigen::Index>(i)) = mesh.V.row(kept[order[i]]);
  }
  out.F.resize(static_cast<Eigen::Index>(indices.size() / 3), 3);
  for (size_t i = 0; i < indices.size(); ++i) {
    out.F(static_cast<Eigen::Index>(i / 3), static_cast<Eigen::Index>(i % 3)) =
        position_of[remap[indices[i]]];
  }
  return out;
}

Mesh ConcatenateMeshes(const Mesh& a, const Mesh& b) {
  Mesh out;
  out.V.resize(a.num_vertices() + b.num_vertices(), 3);
  out.V << a.V, b.V;
  out.F.resize(a.num_faces() + b.num_faces(), 3);
  out.F << a.F, (b.F.array() + static_cast<int32_t>(a.num_vertices())).matrix();
  return out;
}

}  // namespace posetransfer::pipeline::synth
