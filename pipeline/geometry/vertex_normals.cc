#include "pipeline/geometry/vertex_normals.h"

#include <Eigen/Geometry>

namespace posetransfer::pipeline {

Vertices VertexNormals(const Vertices& V, const Faces& F) {
  const Eigen::RowVector3d centroid = V.cast<double>().colwise().mean();
  Eigen::MatrixX3d sum = Eigen::MatrixX3d::Zero(V.rows(), 3);
  double volume = 0.0;  // x 6
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector3d a = (V.row(F(f, 0)).cast<double>() - centroid).transpose();
    const Eigen::Vector3d b = (V.row(F(f, 1)).cast<double>() - centroid).transpose();
    const Eigen::Vector3d c = (V.row(F(f, 2)).cast<double>() - centroid).transpose();
    const Eigen::Vector3d n = (b - a).cross(c - a);  // twice the area, along the normal
    volume += a.dot(b.cross(c));
    for (int corner = 0; corner < 3; ++corner) sum.row(F(f, corner)) += n.transpose();
  }
  const double side = volume < 0.0 ? -1.0 : 1.0;
  Vertices normals(V.rows(), 3);
  for (Eigen::Index v = 0; v < V.rows(); ++v) {
    const double length = sum.row(v).norm();
    normals.row(v) = (sum.row(v) * (length > 0.0 ? side / length : 0.0)).cast<float>();
  }
  return normals;
}

}  // namespace posetransfer::pipeline
