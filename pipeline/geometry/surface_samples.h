// Points spread evenly over a mesh's surface, whatever its vertex density. The networks
// that summarise a whole mesh (facing, keypoints) read them, so that a low-poly character
// with large flat triangles and dense detail looks like the meshes they were trained on;
// training samples meshes the same way (two poses of one mesh share the samples).
//
// The points depend on the mesh's shape only: the order of its vertices, of its faces and
// of the corners inside each face (which Draco's Edgebreaker coding changes) give the
// same points, and a turn about +Y turns them with the mesh.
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

/// The triangles of positive area of F (vertices V) in the order SampleSurface takes them,
/// with their cumulative area (V's units squared): what every sampling of one pose of a
/// mesh shares. Empty when no triangle has positive area.
struct SurfaceOrder {
  std::vector<int64_t> faces;
  std::vector<double> cumulative;
};
SurfaceOrder OrderSurface(const Vertices& V, const Faces& F);

/// `count` points on the triangles F of vertices V (a +Y-up frame, any unit), area-weighted
/// and stratified: point i lies in the triangle holding the (i + u_i) / count quantile of
/// the cumulative area, u_i drawn from `seed`. Triangles come in an order set by their
/// place and shape about +Y: height above the area centroid; for level ones a handed term
/// that tells mirror images apart, then the distance from the vertical axis through the
/// centroid and size (the corners' coordinates only for exact ties). Each point is placed
/// from its triangle's corner opposite the longest side, in winding order. Hence
/// shape-only (see the file comment). Empty when no triangle has positive area. F's
/// indices must be valid for V.
std::vector<SurfacePoint> SampleSurface(const Vertices& V, const Faces& F, int64_t count,
                                        uint64_t seed);
/// The same from `order` = OrderSurface(V, F), made once for several samplings.
std::vector<SurfacePoint> SampleSurface(const Vertices& V, const Faces& F,
                                        const SurfaceOrder& order, int64_t count, uint64_t seed);

/// The positions (#points by 3, V's frame and units) of `points` on the triangles F of
/// vertices V (any pose of the mesh they were sampled on).
Vertices SurfacePositions(const Vertices& V, const Faces& F,
                          const std::vector<SurfacePoint>& points);

/// SurfacePositions of SampleSurface(V, F, count, fixed seed): what the networks read of a
/// client's mesh (in its canonical frame). V when no triangle has positive area (e.g. a
/// point cloud). Another `reading` (>= 0) takes another fixed seed: another set of
/// points spread the same way (PoseTransferNetImpl::set_keypoint_readings).
Vertices SurfaceSamples(const Vertices& V, const Faces& F, int64_t count, int reading = 0);
/// The same from `order` = OrderSurface(V, F), made once for several samplings.
Vertices SurfaceSamples(const Vertices& V, const Faces& F, const SurfaceOrder& order,
                        int64_t count, int reading = 0);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_GEOMETRY_SURFACE_SAMPLES_H_
