#include "pipeline/geometry/vertex_normals.h"

#include <Eigen/Geometry>

namespace posetransfer::pipeline {

namespace {

// Each vertex's area-weighted sum of its triangles' normals (#V by 3, unnormalised), and,
// where `volume` is given, six times the signed volume the triangles enclose about the
// vertices' centroid, in the same walk over the triangles.
Eigen::MatrixX3d NormalSums(const Vertices& V, const Faces& F, double* volume) {
  const Eigen::RowVector3d centroid =
      volume != nullptr ? Eigen::RowVector3d(V.cast<double>().colwise().mean())
                        : Eigen::RowVector3d::Zero();
  if (volume != nullptr) *volume = 0.0;
  Eigen::MatrixX3d sum = Eigen::MatrixX3d::Zero(V.rows(), 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::RowVector3d a = V.row(F(f, 0)).cast<double>() - centroid;
    const Eigen::RowVector3d b = V.row(F(f, 1)).cast<double>() - centroid;
    const Eigen::RowVector3d c = V.row(F(f, 2)).cast<double>() - centroid;
    const Eigen::RowVector3d n = (b - a).cross(c - a);  // twice the area, along the normal
    for (int corner = 0; corner < 3; ++corner) sum.row(F(f, corner)) += n;
    if (volume != nullptr) *volume += a.dot(b.cross(c));
  }
  return sum;
}

// The rows of `sum` scaled to unit length, `sign` times; zero rows stay zero.
Vertices UnitRows(const Eigen::MatrixX3d& sum, double sign) {
  Vertices normals(sum.rows(), 3);
  for (Eigen::Index v = 0; v < sum.rows(); ++v) {
    const double length = sum.row(v).norm();
    normals.row(v) = (sum.row(v) * (length > 0.0 ? sign / length : 0.0)).cast<float>();
  }
  return normals;
}

}  // namespace

Vertices VertexNormals(const Vertices& V, const Faces& F) {
  return UnitRows(NormalSums(V, F, nullptr), 1.0);
}

Vertices OutwardVertexNormals(const Vertices& V, const Faces& F) {
  double volume = 0.0;  // x 6
  const Eigen::MatrixX3d sum = NormalSums(V, F, &volume);
  return UnitRows(sum, volume < 0.0 ? -1.0 : 1.0);
}

}  // namespace posetransfer::pipeline
