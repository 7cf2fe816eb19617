#ifndef POSETRANSFER_PIPELINE_GEOMETRY_UNIQUE_EDGES_H_
#define POSETRANSFER_PIPELINE_GEOMETRY_UNIQUE_EDGES_H_

#include <cstdint>

#include <Eigen/Core>

#include "pipeline/geometry/mesh.h"

namespace posetransfer::pipeline {

/// #E by 2 vertex index pairs.
using Edges = Eigen::Matrix<int32_t, Eigen::Dynamic, 2, Eigen::RowMajor>;

/// Every undirected edge of the #F by 3 triangles `F` once, as (a, b) with a < b, sorted
/// lexicographically. Degenerate edges (a == b, from collapsed triangles) are dropped.
Edges UniqueEdges(const Faces& F);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_GEOMETRY_UNIQUE_EDGES_H_
