// Pose-transfer error metrics exactly as DESIGN.md §3 defines them (the paper's and NPT's).
// Both return raw values in squared mesh units; reports multiply by kMetricReportScale
// (results are quoted "x 1e-4" for humanoids about 1.7 m tall).
#ifndef POSETRANSFER_PIPELINE_GEOMETRY_POSE_METRICS_H_
#define POSETRANSFER_PIPELINE_GEOMETRY_POSE_METRICS_H_

#include "absl/status/statusor.h"
#include "pipeline/geometry/mesh.h"

namespace posetransfer::pipeline {

/// Reported figures are raw metric values times this.
inline constexpr double kMetricReportScale = 1e4;

/// Point-wise mesh distance: the mean over all #V x 3 coordinates of the squared
/// difference between `A` and `B` (both #V by 3, same vertex order) after each is centred
/// on its own bounding-box centre. InvalidArgument when the row counts differ or are 0.
absl::StatusOr<double> PointwiseMeshDistance(const Vertices& A, const Vertices& B);

/// Symmetric Chamfer distance: mean squared distance from each point of A to its nearest
/// point of B, plus the same from B to A, after each set is centred on its own
/// bounding-box centre as for PMD (the convention behind the real development set's
/// published baseline, CD 762.53). A and B are #A by 3 and #B by 3, in any order.
/// InvalidArgument when either is empty.
absl::StatusOr<double> ChamferDistance(const Vertices& A, const Vertices& B);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_GEOMETRY_POSE_METRICS_H_
