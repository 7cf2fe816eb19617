#include "pipeline/geometry/pose_metrics.h"

#include "absl/strings/str_cat.h"
#include "pipeline/geometry/kd_tree.h"

namespace posetransfer::pipeline {
namespace {

Eigen::MatrixXd CenteredOnBox(const Vertices& V) {
  const Eigen::MatrixXd D = V.cast<double>();
  const Eigen::RowVector3d center =
      0.5 * (D.colwise().minCoeff() + D.colwise().maxCoeff());
  return D.rowwise() - center;
}

Vertices CenteredOnBoxFloat(const Vertices& V) { return CenteredOnBox(V).cast<float>(); }

// Mean over the points of `from` of the squared distance to the nearest point of `to`.
double MeanNearestSquared(const Vertices& from, const Vertices& to) {
  const KdTree tree(to);
  double sum = 0.0;
  for (Eigen::Index i = 0; i < from.rows(); ++i) {
    sum += tree.Nearest(from.row(i).transpose()).squared_distance;
  }
  return sum / static_cast<double>(from.rows());
}

}  // namespace

absl::StatusOr<double> PointwiseMeshDistance(const Vertices& A, const Vertices& B) {
  if (A.rows() != B.rows()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "PMD needs meshes in the same vertex order; got ", A.rows(), " and ", B.rows(),
        " vertices"));
  }
  if (A.rows() == 0) return absl::InvalidArgumentError("PMD of empty meshes");
  return (CenteredOnBox(A) - CenteredOnBox(B)).array().square().mean();
}

absl::StatusOr<double> ChamferDistance(const Vertices& A, const Vertices& B) {
  if (A.rows() == 0 || B.rows() == 0) {
    return absl::InvalidArgumentError("Chamfer distance of an empty point set");
  }
  const Vertices a = CenteredOnBoxFloat(A), b = CenteredOnBoxFloat(B);
  return MeanNearestSquared(a, b) + MeanNearestSquared(b, a);
}

}  // namespace posetransfer::pipeline
