#include "pipeline/model/facing_overlay.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include <ATen/ATen.h>

#include "pipeline/kinematics/forward_kinematics.h"
#include "pipeline/model/transfer.h"

namespace posetransfer::pipeline {
namespace {

// Up to kOverlayPoints of `points` (1, N, 3), centred on their bounding-box centre
// (N by 3, float), and the box's largest side.
std::pair<at::Tensor, double> Centred(const at::Tensor& points) {
  const at::Tensor p = EvenlySpaced(points, kOverlayPoints).squeeze(0).to(at::kFloat);
  const at::Tensor lo = std::get<0>(p.min(0)), hi = std::get<0>(p.max(0));
  return {p - (lo + hi) * 0.5, (hi - lo).max().item<double>()};
}

}  // namespace

double OverlayDistance(const at::Tensor& posed, double posed_scale, const at::Tensor& target) {
  const at::Tensor a = Centred(posed).first;
  const auto [b, side] = Centred(target);
  const double unit = std::max(side, 1e-12);
  const at::Tensor d = at::cdist(a * (posed_scale / unit), b / unit).square();  // (N, M)
  return std::get<0>(d.min(1)).mean().item<double>() +
         std::get<0>(d.min(0)).mean().item<double>();
}

double PosedOverlayDistance(PoseTransferNet& net, const MeshAnalysis& source,
                            const at::Tensor& source_weights, const MeshAnalysis& target) {
  const double scale = (SummedBoneLength(net->tree(), target.keypoints) /
                        SummedBoneLength(net->tree(), source.keypoints).clamp_min(1e-12))
                           .item<double>();
  return OverlayDistance(TransferPose(net, source, target, source_weights).refined, scale,
                         target.points);
}

bool OverlayCheckPlausible(double probability, double opposite) {
  return std::min(probability, opposite) >= kFacingOppositeRatio * std::max(probability, opposite) &&
         std::max(probability, opposite) > 0;
}

double HalfTurnLogOdds(double probability, double opposite, double vote_gain) {
  if (!(opposite > 0)) return -std::numeric_limits<double>::infinity();
  if (!(probability > 0)) return std::numeric_limits<double>::infinity();
  return std::log(opposite / probability) + kFacingVoteWeight * vote_gain;
}

bool TurnByOverlay(double log_odds, double distance, double turned_distance) {
  if (!(distance > 0) || !(turned_distance > 0)) return false;
  return log_odds + kFacingOverlayWeight * std::log(distance / turned_distance) > 0;
}

}  // namespace posetransfer::pipeline
