// Points spread evenly over a mesh's surface, whatever its vertex density. The networks
// that summarise a whole mesh (facing, keypoints) read them, so that a low-poly character
// with large flat triangles and dense detail looks like the meshes they were trained on;
// training samples meshes the same way (two poses of one mesh share the samples).
#ifndef POSETRANSFER_PIPELINE_GEOMETRY_SURFACE_SAMPLES_H_
#define POSETRANSFER_PIPELINE_GEOMETRY_SURFACE_SAMPLES_H_

#include <cstdint>
#include <vector>

#include "pipeline/geometry/mesh.h"

namespace posetransfer::pipeline {

/// A point of a triangle: face index and barycentric weights of its 2nd and 3rd corner.
struct SurfacePoint {
  int32_t face;
  float b1, b2;
};

/// `count` points on the triangles of `mesh`, area-weighted and stratified (point i lies
/// in the triangle holding the (i + u_i) / count quantile of the cumulative area, u_i
/// drawn from `seed`), so in triangle order. Empty when no triangle has positive area.
/// The same mesh and seed always give the same points. `mesh` must pass Validate().
std::vector<SurfacePoint> SampleSurface(const Mesh& mesh, int64_t count, uint64_t seed);

/// The positions (#points by 3, V's frame and units) of `points` on the triangles F of
/// vertices V (any pose of the mesh they were sampled on).
Vertices SurfacePositions(const Vertices& V, const Faces& F,
                          const std::vector<SurfacePoint>& points);

/// SurfacePositions of SampleSurface(mesh, count, fixed seed): what the networks read of a
/// client's mesh. The vertices when no triangle has positive area (e.g. a point cloud).
Vertices SurfaceSamples(const Mesh& mesh, int64_t count);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_GEOMETRY_SURFACE_SAMPLES_H_
