#include "pipeline/geometry/mesh.h"

#include <cmath>

#include "absl/strings/str_cat.h"

namespace posetransfer::pipeline {

absl::Status CheckMeshSize(int64_t num_vertices, int64_t num_faces, const MeshLimits& limits) {
  if (num_vertices > limits.max_vertices) {
    return absl::ResourceExhaustedError(absl::StrCat("mesh has ", num_vertices,
                                                     " vertices; at most ",
                                                     limits.max_vertices, " are accepted"));
  }
  if (num_faces > limits.max_faces) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "mesh has ", num_faces, " faces; at most ", limits.max_faces, " are accepted"));
  }
  return absl::OkStatus();
}

absl::Status Mesh::Validate(const MeshLimits& limits) const {
  const int64_t n = num_vertices();
  const int64_t m = num_faces();
  if (absl::Status size = CheckMeshSize(n, m, limits); !size.ok()) return size;
  if (n < 3) {
    return absl::InvalidArgumentError(
        absl::StrCat("mesh has ", n, " vertices; at least 3 are needed"));
  }
  if (limits.require_faces && m == 0) {
    return absl::InvalidArgumentError("mesh has no faces; a triangle mesh is needed");
  }
  for (int64_t i = 0; i < n; ++i) {
    if (!std::isfinite(V(i, 0)) || !std::isfinite(V(i, 1)) || !std::isfinite(V(i, 2))) {
      return absl::InvalidArgumentError(absl::StrCat(
          "vertex ", i, " has a non-finite coordinate (", V(i, 0), ", ", V(i, 1), ", ",
          V(i, 2), ")"));
    }
  }
  const Eigen::RowVector3f extent = V.colwise().maxCoeff() - V.colwise().minCoeff();
  if (extent.maxCoeff() <= 0.0f) {
    return absl::InvalidArgumentError(
        "mesh is degenerate: all vertices are at the same position");
  }
  for (int64_t f = 0; f < m; ++f) {
    for (int c = 0; c < 3; ++c) {
      const int32_t index = F(f, c);
      if (index < 0 || index >= n) {
        return absl::InvalidArgumentError(absl::StrCat(
            "face ", f, " refers to vertex ", index, " but the mesh has ", n,
            " vertices"));
      }
    }
  }
  return absl::OkStatus();
}

}  // namespace posetransfer::pipeline
