#include "pipeline/geometry/vertex_normals.h"

#include <Eigen/Geometry>

namespace posetransfer::pipeline {

Vertices VertexNormals(const Vertices& V, const Faces& F) {
  Eigen::MatrixX3d sum = Eigen::MatrixX3d::Zero(V.rows(), 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::RowVector3d a = V.row(F(f, 0)).cast<double>();
    const Eigen::RowVector3d b = V.row(F(f, 1)).cast<double>();
    const Eigen::RowVector3d c = V.row(F(f, 2)).cast<double>();
    const Eigen::RowVector3d n = (b - a).cross(c - a);  // twice the area, along the normal
    for (int corner = 0; corner < 3; ++corner) sum.row(F(f, corner)) += n;
  }
  Vertices normals(V.rows(), 3);
  for (Eigen::Index v = 0; v < V.rows(); ++v) {
    const double length = sum.row(v).norm();
    normals.row(v) = (sum.row(v) * (length > 0.0 ? 1.0 / length : 0.0)).cast<float>();
  }
  return normals;
}

Vertices OutwardVertexNormals(const Vertices& V, const Faces& F) {
  const Eigen::RowVector3d centroid = V.cast<double>().colwise().mean();
  double volume = 0.0;  // x 6
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::RowVector3d a = V.row(F(f, 0)).cast<double>() - centroid;
    const Eigen::RowVector3d b = V.row(F(f, 1)).cast<double>() - centroid;
    const Eigen::RowVector3d c = V.row(F(f, 2)).cast<double>() - centroid;
    volume += a.dot(b.cross(c));
  }
  Vertices normals = VertexNormals(V, F);
  if (volume < 0.0) normals = -normals;
  return normals;
}

}  // namespace posetransfer::pipeline
