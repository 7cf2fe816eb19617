#include "pipeline/inference/given_rig.h"

#include <cmath>

#include "absl/strings/str_cat.h"

namespace posetransfer::pipeline {

absl::Status ValidateGivenKeypoints(const Keypoints& keypoints, int64_t joints,
                                    absl::string_view tree) {
  if (keypoints.rows() != joints) {
    return absl::InvalidArgumentError(absl::StrCat("given keypoints: ", keypoints.rows(),
                                                   " rows, but ", tree, " has ", joints,
                                                   " joints (one row each)"));
  }
  if (!keypoints.allFinite()) {
    return absl::InvalidArgumentError("given keypoints hold NaN or infinite coordinates");
  }
  return absl::OkStatus();
}

absl::Status ValidateGivenWeights(const AttributeValues& weights, int64_t vertices,
                                  int64_t joints) {
  if (weights.rows() != vertices || weights.cols() != joints) {
    return absl::InvalidArgumentError(
        absl::StrCat("given skinning weights: ", weights.rows(), " by ", weights.cols(),
                     ", but the mesh has ", vertices, " vertices and the skeleton ", joints,
                     " joints (one row per vertex, one column per joint)"));
  }
  if (!weights.allFinite() || (weights.array() < 0).any()) {
    return absl::InvalidArgumentError(
        "given skinning weights hold negative, NaN or infinite values");
  }
  for (Eigen::Index i = 0; i < weights.rows(); ++i) {
    const float sum = weights.row(i).sum();
    if (std::abs(sum - 1.0f) > kGivenWeightsSumTolerance) {
      return absl::InvalidArgumentError(
          absl::StrCat("given skinning weights: vertex ", i, "'s sum to ", sum, ", not 1"));
    }
  }
  return absl::OkStatus();
}

}  // namespace posetransfer::pipeline
