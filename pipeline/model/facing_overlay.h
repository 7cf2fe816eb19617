// The overlay check of a transfer's facing. One mesh alone cannot always say which way it
// faces (a body lying face down reads much like one lying on its back, a half turn
// round), but a pair can: where the target's estimated facing is ambiguous, read the
// target the other way round as well, pose the source both ways, and keep the reading
// whose result lies closer over the target's surface, unless the facing network and the
// vote check are sure enough of the first. Only the two meshes' relative facing matters
// to a transfer (both a half turn off pose the source about as well as neither), so the
// source's reading is kept and only the target's turned. The check does not run for
// ambiguous sources: a poorly read source misleads the overlay (docs/learned-pipeline.md).
#ifndef POSETRANSFER_PIPELINE_MODEL_FACING_OVERLAY_H_
#define POSETRANSFER_PIPELINE_MODEL_FACING_OVERLAY_H_

#include <cstdint>

#include <ATen/core/Tensor.h>

#include "pipeline/model/pose_transfer_net.h"

namespace posetransfer::pipeline {

/// Points of each set that OverlayDistance reads at most (evenly spaced in input order).
inline constexpr int64_t kOverlayPoints = 1024;
/// Weight of the overlay's evidence against the facing network's odds (TurnByOverlay).
inline constexpr double kFacingOverlayWeight = 4.0;

/// Symmetric Chamfer distance between a posed source and its target, which need not
/// share a frame or a unit: `posed` (1, N, 3) is scaled by `posed_scale` (the ratio of the
/// target's skeleton size to the source's, in their own units), each set is centred on its
/// bounding-box centre, both are divided by the target's largest side, and the mean
/// squared distance from each of up to kOverlayPoints of one to the nearest of the
/// other's is summed both ways. `target` (1, M, 3). Unitless.
double OverlayDistance(const at::Tensor& posed, double posed_scale, const at::Tensor& target);

/// OverlayDistance of the source posed by a reading of the target (TransferPose, refined
/// result, taking the target's orientation) to that reading's points, the result scaled by
/// the ratio of the two skeletons' summed bone lengths. Analyses in their canonical frames;
/// `source_weights` (1, N, K).
double PosedOverlayDistance(PoseTransferNet& net, const MeshAnalysis& source,
                            const at::Tensor& source_weights, const MeshAnalysis& target);

/// Whether the check runs at all: of the facing network's probability near the target's
/// facing and near its opposite (FacingReport::probability, ::opposite), the smaller is at
/// least kFacingOppositeRatio of the larger (the vote check's gate; a facing the vote
/// check turned round passes it too) and the larger is positive.
bool OverlayCheckPlausible(double probability, double opposite);

/// Log-odds that a mesh's estimated facing is a half turn off, from what the analysis
/// knows: log(opposite / probability), the facing network's probabilities near the
/// opposite of the facing used and near it (FacingReport), plus kFacingVoteWeight x
/// `vote_gain`, the vote check's gain at the facing used (MeshAnalysis::facing_vote_gain;
/// 0 where the vote check did not read the mesh). Negative where the facing used is the
/// likelier one; -infinity where `opposite` is 0.
double HalfTurnLogOdds(double probability, double opposite, double vote_gain);

/// Whether to read the target turned round: `log_odds` (HalfTurnLogOdds of the target) +
/// kFacingOverlayWeight x log(distance / turned_distance) > 0, for the OverlayDistance of
/// the source posed by the target as read and as read turned round. Never for distances
/// that are not positive.
bool TurnByOverlay(double log_odds, double distance, double turned_distance);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_MODEL_FACING_OVERLAY_H_
