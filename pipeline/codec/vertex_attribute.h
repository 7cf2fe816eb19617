#ifndef POSETRANSFER_PIPELINE_CODEC_VERTEX_ATTRIBUTE_H_
#define POSETRANSFER_PIPELINE_CODEC_VERTEX_ATTRIBUTE_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "pipeline/geometry/mesh.h"

namespace posetransfer::pipeline {

/// #V by C per-vertex values (e.g. skinning weights, C = K joints), row-major.
using AttributeValues = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// A named per-vertex float attribute carried next to a mesh, rows in vertex order.
struct VertexAttribute {
  std::string name;
  AttributeValues values;
};

/// A mesh plus any number of named per-vertex attributes.
struct AttributedMesh {
  Mesh mesh;
  std::vector<VertexAttribute> attributes;
};

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_CODEC_VERTEX_ATTRIBUTE_H_
