#ifndef POSETRANSFER_PIPELINE_GEOMETRY_VERTEX_NORMALS_H_
#define POSETRANSFER_PIPELINE_GEOMETRY_VERTEX_NORMALS_H_

#include "pipeline/geometry/mesh.h"

namespace posetransfer::pipeline {

/// Unit vertex normals (#V by 3, the frame of `V`) of the #V by 3 positions `V` and the
/// #F by 3 triangles `F` (indices valid, as Mesh::Validate checks): each the area-weighted
/// sum of its triangles' normals, on the side the triangles' winding gives (counter-
/// clockwise seen from the front). A vertex on no triangle of non-zero area gets a zero row.
Vertices VertexNormals(const Vertices& V, const Faces& F);

/// VertexNormals pointing out of the surface whichever winding the mesh has: all are
/// turned round when the volume the triangles enclose (signed, about the vertices'
/// centroid) is negative, i.e. the triangles wind clockwise seen from outside.
Vertices OutwardVertexNormals(const Vertices& V, const Faces& F);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_GEOMETRY_VERTEX_NORMALS_H_
