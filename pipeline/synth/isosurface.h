// Triangle meshes from implicit fields: marching tetrahedra on a regular grid, then
// quadric simplification to a vertex budget.
#ifndef POSETRANSFER_PIPELINE_SYNTH_ISOSURFACE_H_
#define POSETRANSFER_PIPELINE_SYNTH_ISOSURFACE_H_

#include <cstdint>
#include <functional>

#include <Eigen/Geometry>

#include "pipeline/geometry/mesh.h"

namespace posetransfer::pipeline::synth {

/// The zero level set of `field` (negative inside) inside `box`, sampled every `spacing`
/// metres, as a closed, consistently outward-oriented triangle mesh (each grid cube split
/// into 6 tetrahedra along its main diagonal, so neighbouring cubes agree and the surface
/// is watertight wherever it stays inside the box).
Mesh ExtractIsosurface(const std::function<double(const Eigen::Vector3d&)>& field,
                       const Eigen::AlignedBox3d& box, double spacing);

/// Simplifies `mesh` towards `target_vertices` vertices with meshoptimizer's
/// edge-collapse simplifier, drops unreferenced vertices, and shuffles vertex order with
/// `seed` (real assets have no spatially sorted order). Returns the mesh unchanged in
/// shape when it is already small enough.
Mesh SimplifyMesh(const Mesh& mesh, int64_t target_vertices, uint64_t seed);

/// `a` followed by `b` (faces of b renumbered).
Mesh ConcatenateMeshes(const Mesh& a, const Mesh& b);

}  // namespace posetransfer::pipeline::synth

#endif  // POSETRANSFER_PIPELINE_SYNTH_ISOSURFACE_H_
