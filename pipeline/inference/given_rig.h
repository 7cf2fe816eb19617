// A client's own rig of a mesh (its joints, and a source's skinning weights) standing in
// for what the model reads of it: the checks that the runner (PoseTransferRunner::Analyze)
// and the server's request decoding both make. Free of LibTorch.
#ifndef POSETRANSFER_PIPELINE_INFERENCE_GIVEN_RIG_H_
#define POSETRANSFER_PIPELINE_INFERENCE_GIVEN_RIG_H_

#include <cstdint>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "pipeline/codec/vertex_attribute.h"
#include "pipeline/data/mesh_record.h"

namespace posetransfer::pipeline {

/// How far from 1 a row of given skinning weights may sum.
inline constexpr float kGivenWeightsSumTolerance = 1e-3f;

/// OK where `keypoints` (K by 3, any frame) can stand for the joints of skeleton `tree`
/// of `joints` joints: one finite row per joint. InvalidArgument otherwise.
absl::Status ValidateGivenKeypoints(const Keypoints& keypoints, int64_t joints,
                                    absl::string_view tree);

/// OK where `weights` can stand for a source's skinning weights: `vertices` rows of
/// `joints` finite, non-negative values, each row summing to 1 within
/// kGivenWeightsSumTolerance. InvalidArgument naming the first fault otherwise.
absl::Status ValidateGivenWeights(const AttributeValues& weights, int64_t vertices,
                                  int64_t joints);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_INFERENCE_GIVEN_RIG_H_
