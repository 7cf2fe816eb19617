// A triangle mesh as the pipeline sees it, and the checks every mesh from outside passes.
//
// Conventions (DESIGN.md §3): units are metres, +Y is up and characters face +Z unless a
// caller says otherwise; vertex buffers are #V by 3 float, row-major; faces are #F by 3
// int32 indices into the vertex rows, counter-clockwise seen from outside.
#ifndef POSETRANSFER_PIPELINE_GEOMETRY_MESH_H_
#define POSETRANSFER_PIPELINE_GEOMETRY_MESH_H_

#include <cstdint>

#include <Eigen/Core>

#include "absl/status/status.h"

namespace posetransfer::pipeline {

/// #V by 3 vertex positions, row-major so that a row is one xyz triple in memory.
using Vertices = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;
/// #F by 3 vertex indices per triangle.
using Faces = Eigen::Matrix<int32_t, Eigen::Dynamic, 3, Eigen::RowMajor>;

/// Bounds applied to meshes from untrusted sources.
struct MeshLimits {
  /// Most vertices accepted; the service's default is 200,000.
  int64_t max_vertices = 200'000;
  /// Most triangles accepted.
  int64_t max_faces = 400'000;
  /// When true a mesh without triangles (a point cloud) is refused.
  bool require_faces = true;
};

/// ResourceExhausted when `num_vertices` or `num_faces` exceeds `limits`: lets decoders
/// refuse oversized inputs before allocating for them.
absl::Status CheckMeshSize(int64_t num_vertices, int64_t num_faces, const MeshLimits& limits);

struct Mesh {
  Vertices V;
  Faces F;

  int64_t num_vertices() const { return V.rows(); }
  int64_t num_faces() const { return F.rows(); }

  /// OK when the mesh is usable: at least 3 vertices, every coordinate finite, not all
  /// vertices coincident, every face index in [0, #V), at least one triangle unless
  /// `limits.require_faces` is false, and counts within `limits`.
  /// Returns InvalidArgument for malformed meshes and ResourceExhausted for meshes over
  /// the limits; the message names the first offending vertex or face.
  absl::Status Validate(const MeshLimits& limits = {}) const;
};

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_GEOMETRY_MESH_H_
