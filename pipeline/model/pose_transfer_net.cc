#include "pipeline/model/pose_transfer_net.h"

#include <cmath>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

#include <ATen/Parallel.h>
#include <Eigen/Core>

#include "pipeline/geometry/kd_tree.h"
#include "pipeline/geometry/mesh.h"
#include "pipeline/kinematics/twist_references.h"

namespace posetransfer::pipeline {
namespace {

// Yaw bins c - 1, c, c + 1 (wrapping) of bins c (B, 1). (B, 3).
at::Tensor BinAndNeighbours(const at::Tensor& c) {
  return at::cat({(c - 1).remainder(kFacingBins), c, (c + 1).remainder(kFacingBins)}, 1);
}

// The probability (B,) that yaw-bin probabilities p (B, kFacingBins) give bins c (B, 1)
// and their neighbours.
at::Tensor ProbabilityNearBin(const at::Tensor& p, const at::Tensor& c) {
  return p.gather(1, BinAndNeighbours(c)).sum(1);
}

// Keypoints (B, K, 3) voted by N points: sum_i softmax_i(s_ik) (anchor_ik + 0.1 o_ik) for
// scores (B, N, K, 4) = (s, o) and anchors broadcastable to (B, N, K, 3).
at::Tensor SoftVote(const at::Tensor& scores, const at::Tensor& anchors) {
  const at::Tensor weight = at::softmax(scores.select(-1, 0), /*dim=*/1);  // (B, N, K)
  return (weight.unsqueeze(-1) * (anchors + scores.narrow(-1, 1, 3) * 0.1)).sum(1);
}

// Per-point (or per-row) MLP: Linear + GELU between layers, none after the last.
torch::nn::Sequential Mlp(const std::vector<int64_t>& widths) {
  torch::nn::Sequential seq;
  for (size_t i = 0; i + 1 < widths.size(); ++i) {
    seq->push_back(torch::nn::Linear(widths[i], widths[i + 1]));
    if (i + 2 < widths.size()) seq->push_back(torch::nn::GELU());
  }
  return seq;
}

// Bone segment ends (B, K, 3) for the tree, following the same rule as the generator's
// skinning weights.
at::Tensor BoneEnds(const KinematicTree& tree, const at::Tensor& joints) {
  std::vector<at::Tensor> ends;
  for (int k = 0; k < tree.num_joints(); ++k) {
    const at::Tensor j = joints.select(1, k);
    ends.push_back(tree.is_leaf(k)
                       ? j + kLeafBoneExtension * (j - joints.select(1, tree.parents()[k]))
                       : joints.select(1, tree.primary_child()[k]));
  }
  return at::stack(ends, 1);
}

}  // namespace

std::vector<int64_t> MirrorJoints(const KinematicTree& tree) {
  std::vector<int64_t> mirror(static_cast<size_t>(tree.num_joints()));
  for (int j = 0; j < tree.num_joints(); ++j) {
    std::string name = tree.joint_names()[j];
    const size_t left = name.find("left"), right = name.find("right");
    if (left != std::string::npos) name.replace(left, 4, "right");
    else if (right != std::string::npos) name.replace(right, 5, "left");
    const absl::StatusOr<int> partner = tree.JointIndex(name);
    if (!partner.ok()) return {};
    mirror[j] = *partner;
  }
  return mirror;
}

at::Tensor FacingFromJoints(const KinematicTree& tree, const at::Tensor& joints) {
  at::Tensor forward;
  if (tree.JointIndex("left_hip").ok() && tree.JointIndex("right_hip").ok()) {
    const at::Tensor across = joints.select(1, *tree.JointIndex("left_hip")) -
                              joints.select(1, *tree.JointIndex("right_hip"));
    // (x, y, z) x (0, 1, 0) = (-z, 0, x).
    forward = at::stack({-across.select(-1, 2), across.select(-1, 0)}, -1);  // (x, z)
  } else {
    const at::Tensor along = joints.select(1, tree.primary_child()[0]) - joints.select(1, 0);
    forward = at::stack({along.select(-1, 0), along.select(-1, 2)}, -1);
  }
  // yaw with R_y(yaw) (0, 0, 1) = (sin, 0, cos): cos = forward.z, sin = forward.x.
  const at::Tensor cs = at::stack({forward.select(-1, 1), forward.select(-1, 0)}, -1);
  return cs / cs.norm(2, -1, true).clamp_min(1e-9);
}

at::Tensor FacingBin(const at::Tensor& cos_sin) {
  const at::Tensor angle = at::atan2(cos_sin.select(-1, 1), cos_sin.select(-1, 0));  // (-pi, pi]
  return ((angle + M_PI) / (2 * M_PI) * kFacingBins).floor().clamp(0, kFacingBins - 1).to(at::kLong);
}

at::Tensor YawRotation(const at::Tensor& cos_sin) {
  const at::Tensor cs = cos_sin / cos_sin.norm(2, -1, true).clamp_min(1e-9);
  const at::Tensor c = cs.select(-1, 0), s = cs.select(-1, 1);
  const at::Tensor o = at::zeros_like(c), i = at::ones_like(c);
  return at::stack({c, o, s, o, i, o, -s, o, c}, -1).view({-1, 3, 3});
}

at::Tensor NearestNeighbours(const at::Tensor& points, int64_t k) {
  const at::Tensor p = points.detach().to(at::kCPU, at::kFloat).contiguous();
  const int64_t b = p.size(0), n = p.size(1);
  TORCH_CHECK(k < n, "NearestNeighbours: k = ", k, " needs more than ", n, " points");
  at::Tensor out = at::empty({b, n, k}, at::kLong);
  for (int64_t i = 0; i < b; ++i) {
    const Eigen::Map<const Vertices> P(p[i].data_ptr<float>(), n, 3);
    const KdTree tree(P);
    int64_t* rows = out[i].data_ptr<int64_t>();
    at::parallel_for(0, n, 64, [&](int64_t begin, int64_t end) {
      std::vector<KdTree::Neighbor> found;
      for (int64_t j = begin; j < end; ++j) {
        // Itself and its k nearest others (itself need not come first among duplicates).
        tree.KNearest(P.row(j).transpose(), static_cast<int>(k + 1), &found);
        int64_t taken = 0;
        for (const KdTree::Neighbor& f : found) {
          if (f.index != j && taken < k) rows[j * k + taken++] = f.index;
        }
      }
    });
  }
  return out.to(points.device());
}

at::Tensor NearestToCentres(const at::Tensor& points, const at::Tensor& centres, int64_t count) {
  const at::Tensor p = points.detach().to(at::kCPU, at::kFloat).contiguous();
  const at::Tensor c = centres.detach().to(at::kCPU, at::kFloat).contiguous();
  const int64_t b = p.size(0), n = p.size(1), k = c.size(1), m = std::min(count, n);
  at::Tensor out = at::empty({b, k, m}, at::kLong);
  for (int64_t i = 0; i < b; ++i) {
    const Eigen::Map<const Vertices> P(p[i].data_ptr<float>(), n, 3);
    const Eigen::Map<const Vertices> C(c[i].data_ptr<float>(), k, 3);
    const KdTree tree(P);
    int64_t* rows = out[i].data_ptr<int64_t>();
    std::vector<KdTree::Neighbor> found;
    for (int64_t j = 0; j < k; ++j) {
      tree.KNearest(C.row(j).transpose(), static_cast<int>(m), &found);
      for (int64_t t = 0; t < m; ++t) rows[j * m + t] = found[static_cast<size_t>(t)].index;
    }
  }
  return out.to(points.device());
}

at::Tensor GatherNeighbours(const at::Tensor& values, const at::Tensor& neighbours) {
  const int64_t b = values.size(0), n = neighbours.size(1), k = neighbours.size(-1),
                c = values.size(-1);
  return values.gather(1, neighbours.reshape({b, n * k, 1}).expand({b, n * k, c}))
      .view({b, n, k, c});
}

at::Tensor NeighbourOffsets(const at::Tensor& points, const at::Tensor& neighbours) {
  return GatherNeighbours(points, neighbours) - points.unsqueeze(2);
}

at::Tensor FeatureNeighbours(const at::Tensor& features, int64_t k) {
  TORCH_CHECK(k < features.size(1), "FeatureNeighbours: k = ", k, " needs more than ",
              features.size(1), " rows");
  torch::NoGradGuard no_grad;
  const at::Tensor f = features.detach();
  const at::Tensor sq = f.square().sum(-1);  // (B, N)
  at::Tensor d = sq.unsqueeze(2) + sq.unsqueeze(1) - 2.0 * at::matmul(f, f.transpose(1, 2));
  d.diagonal(0, 1, 2).fill_(std::numeric_limits<float>::infinity());
  return std::get<1>(d.topk(k, -1, /*largest=*/false, /*sorted=*/true));
}

absl::Status PoseTransferNetOptions::Validate() const {
  if (local_width < 1 || global_width < 1 || hidden_width < 1 || keypoint_neighbours < 0) {
    return absl::InvalidArgumentError("network widths must be positive, keypoint_neighbours >= 0");
  }
  if (facing_points < 16 || facing_neighbours < 1) {
    return absl::InvalidArgumentError("facing_points must be >= 16 and facing_neighbours >= 1");
  }
  if (surface_samples != 0 && surface_samples < 16) {
    return absl::InvalidArgumentError("surface_samples must be 0 (read the vertices) or >= 16");
  }
  if (keypoint_context_layers < 0 || (keypoint_context_layers > 0 && keypoint_neighbours == 0)) {
    return absl::InvalidArgumentError(
        "keypoint_context_layers must be >= 0, and needs keypoint_neighbours > 0");
  }
  if (facing_check && keypoint_neighbours == 0) {
    return absl::InvalidArgumentError(
        "facing_check reads the keypoint detector's own encoder: keypoint_neighbours must be > 0");
  }
  return absl::OkStatus();
}

at::Tensor EvenlySpaced(const at::Tensor& points, int64_t count) {
  const int64_t n = points.size(1);
  if (n <= count) return points;
  return points.index_select(1, at::linspace(0, n - 1, count, points.options()).to(at::kLong));
}

at::Tensor EdgeInputs(const at::Tensor& points, int64_t k, at::Tensor* neighbours) {
  const int64_t b = points.size(0), m = points.size(1);
  k = std::min<int64_t>(k, m - 1);
  at::Tensor found;
  if (neighbours == nullptr) neighbours = &found;
  if (!neighbours->defined()) *neighbours = NearestNeighbours(points, k);
  const at::Tensor offsets = NeighbourOffsets(points, *neighbours);  // (B, M, k, 3)
  return at::cat({points.unsqueeze(2).expand({b, m, k, 3}), offsets * 10.0}, -1);
}

at::Tensor ForwardWithMeshFeatures(torch::nn::Sequential& mlp,
                                   const std::vector<at::Tensor>& parts) {
  const torch::nn::LinearImpl& first = *mlp->ptr<torch::nn::LinearImpl>(0);
  std::vector<at::Tensor> point_parts, point_weights, mesh_parts, mesh_weights;
  int64_t column = 0;
  for (const at::Tensor& part : parts) {
    const int64_t width = part.size(-1);
    const at::Tensor w = first.weight.narrow(1, column, width);  // (out, width)
    column += width;
    (part.dim() == 3 ? point_parts : mesh_parts).push_back(part);
    (part.dim() == 3 ? point_weights : mesh_weights).push_back(w);
  }
  at::Tensor per_mesh = first.bias;  // (out) or (B, out)
  if (!mesh_parts.empty()) {
    per_mesh = at::addmm(first.bias, at::cat(mesh_parts, -1), at::cat(mesh_weights, 1).t());
  }
  at::Tensor y = at::matmul(at::cat(point_parts, -1), at::cat(point_weights, 1).t()) +
                 (per_mesh.dim() == 2 ? per_mesh.unsqueeze(1) : per_mesh);
  for (auto it = mlp->begin() + 1; it != mlp->end(); ++it) y = it->forward<at::Tensor>(y);
  return y;
}

at::Tensor BoneOffsets(const KinematicTree& tree, const at::Tensor& points,
                       const at::Tensor& joints) {
  const at::Tensor a = joints.unsqueeze(1);                      // (B, 1, K, 3)
  const at::Tensor ab = BoneEnds(tree, joints).unsqueeze(1) - a;  // (B, 1, K, 3)
  const at::Tensor ap = points.unsqueeze(2) - a;                  // (B, N, K, 3)
  const at::Tensor t =
      ((ap * ab).sum(-1) / ab.square().sum(-1).clamp_min(1e-12)).clamp(0.0, 1.0);
  return ap - t.unsqueeze(-1) * ab;
}

at::Tensor BoneDistances(const KinematicTree& tree, const at::Tensor& points,
                         const at::Tensor& joints) {
  return BoneOffsets(tree, points, joints).square().sum(-1).clamp_min(1e-12).sqrt();
}

PoseTransferNetImpl::PoseTransferNetImpl(const KinematicTree& tree,
                                         const PoseTransferNetOptions& options)
    : torch::nn::Module("PoseTransferNet"),
      tree_(tree),
      options_(options),
      mirror_(MirrorJoints(tree)),
      twist_references_(TwistReferences(tree)) {
  const int64_t k = tree.num_joints();
  const int64_t l = options.local_width, g = options.global_width, h = options.hidden_width;
  facing_edges_ = register_module("facing_edges", Mlp({6, l, l}));
  facing_encoder_ = register_module("facing_encoder", Mlp({3 + l, 2 * l, g}));
  facing_head_ = register_module("facing_head", Mlp({g, h, kFacingBins}));
  if (options.keypoint_neighbours > 0) {
    keypoint_edges_ = register_module("keypoint_edges", Mlp({6, l, l}));
    keypoint_encoder_ = register_module("keypoint_encoder", Mlp({3 + l, 2 * l, g}));
  }
  for (int i = 0; i < options.keypoint_context_layers; ++i) {
    keypoint_context_.push_back(
        register_module("keypoint_context" + std::to_string(i), Mlp({2 * l + 3, l, l})));
  }
  if (options.keypoint_refinement) {
    keypoint_refine_head_ =
        register_module("keypoint_refine_head", Mlp({l + 3 * k + g, h, h, 4 * k}));
  }
  if (options.facing_check) {
    facing_check_head_ = register_module("facing_check_head", Mlp({g, h, 1}));
  }
  if (options.keypoint_crops) {
    keypoint_crop_near_ = register_module("keypoint_crop_near", Mlp({3, l, 2 * l}));
    keypoint_crop_wide_ = register_module("keypoint_crop_wide", Mlp({3, l, 2 * l}));
    keypoint_crop_head_ =
        register_module("keypoint_crop_head", Mlp({4 * l + 4 * k, h, h, 3}));
  }
  local_ = register_module("local_encoder", Mlp({3, l, l}));
  // Not "global": module names become identifiers in the saved TorchScript archive.
  global_ = register_module("global_encoder", Mlp({l, 2 * l, g}));
  keypoint_head_ = register_module("keypoint_head", Mlp({l + g, h, h, 4 * k}));
  twist_head_ = register_module("twist_head", Mlp({g + 3 * k, h, h, 2 * k}));
  skin_head_ = register_module("skin_head", Mlp({l + g + k, h, h, k}));
  refine_head_ = register_module("refine_head", Mlp({6 + l + g + g, h, h, 3}));
  // Start the refiners at zero offsets: training begins from plain LBS and from the
  // first stage's keypoints.
  torch::NoGradGuard no_grad;
  // The context layers start adding nothing: the detector starts as it was without them.
  std::vector<torch::nn::Sequential*> from_zero = {&refine_head_, &keypoint_refine_head_,
                                                   &keypoint_crop_head_};
  for (torch::nn::Sequential& layer : keypoint_context_) from_zero.push_back(&layer);
  for (torch::nn::Sequential* head : from_zero) {
    if (!*head) continue;
    auto last = (*head)->ptr<torch::nn::LinearImpl>((*head)->size() - 1);
    last->weight.zero_();
    last->bias.zero_();
  }
}

at::Tensor PoseTransferNetImpl::FacingLogits(const at::Tensor& points,
                                             const at::Tensor& neighbours) {
  const at::Tensor p = EvenlySpaced(points, options_.facing_points);
  at::Tensor found = neighbours;
  const at::Tensor local = std::get<0>(
      facing_edges_->forward(EdgeInputs(p, options_.facing_neighbours, &found)).max(2));
  return facing_head_->forward(
      std::get<0>(facing_encoder_->forward(at::cat({p, local}, -1)).max(1)));
}

at::Tensor PoseTransferNetImpl::FacingCheckLogits(const at::Tensor& points,
                                                  const at::Tensor& facing) {
  TORCH_CHECK(facing_check_head_, "FacingCheckLogits: the network has no facing check");
  at::Tensor global;
  {
    torch::NoGradGuard no_grad;
    global = KeypointFeatures(at::matmul(points, YawRotation(facing)), MeshAnalysis()).global;
  }
  return facing_check_head_->forward(global).squeeze(-1);
}

at::Tensor PoseTransferNetImpl::FacingLogProbsOverTurns(const at::Tensor& points,
                                                       const std::vector<int64_t>& turn_indices) {
  const int64_t b = points.size(0), n = points.size(1), m = options_.facing_points;
  // Interleaved subsets: points o, o + stride, ... (each spread like the whole).
  const int64_t stride = std::max<int64_t>(1, n / m);
  const int64_t subsets = std::min(stride, kFacingSubsets);
  std::vector<at::Tensor> parts;
  for (int64_t o = 0; o < subsets; ++o) {
    parts.push_back(subsets == 1 ? points : points.slice(1, o, n, stride).narrow(1, 0, m));
  }
  // (1, S, B, m', 3) with m' = min(m, n): what FacingLogits reads of each subset. A turn
  // about +Y leaves every point's nearest others as they were: found once for all turns.
  const at::Tensor stacked = EvenlySpaced(at::cat(parts), m).view({1, subsets, b, -1, 3});
  const at::Tensor neighbours =
      NearestNeighbours(stacked.flatten(0, 2), std::min<int64_t>(options_.facing_neighbours,
                                                                 stacked.size(3) - 1));
  at::Tensor sum = at::zeros({b, kFacingBins}, points.options());
  // Two turns per batch: the network's cost grows faster than its batch beyond that.
  constexpr size_t kTurnsPerBatch = 2;
  for (size_t first = 0; first < turn_indices.size(); first += kTurnsPerBatch) {
    const size_t last = std::min(first + kTurnsPerBatch, turn_indices.size());
    std::vector<at::Tensor> turns;
    for (size_t i = first; i < last; ++i) {
      const double angle = turn_indices[i] * (2 * M_PI / kFacingTurns);
      const at::Tensor cs = at::tensor({std::cos(angle), std::sin(angle)}, points.options()).view({1, 2});
      // Rows p R^T turn the points, and their facing, by `angle`.
      turns.push_back(YawRotation(cs).transpose(-1, -2));
    }
    const int64_t count = static_cast<int64_t>(turns.size());
    // (T, S, B, m', 3): every subset in each of these turns, one batch for the network.
    const at::Tensor turned = at::matmul(stacked, at::cat(turns, 0).view({count, 1, 1, 3, 3}));
    const at::Tensor log_p = at::log_softmax(FacingLogits(turned.flatten(0, 2),
                                                          neighbours.repeat({count, 1, 1})),
                                             -1)
                                 .view({count, subsets, b, kFacingBins})
                                 .mean(1);
    // Turn t moves bin i to bin i + shift: its score for bin i sits at i + shift.
    for (size_t i = first; i < last; ++i) {
      sum = sum + at::roll(log_p[static_cast<int64_t>(i - first)],
                           -turn_indices[i] * (kFacingBins / kFacingTurns), -1);
    }
  }
  return sum / static_cast<double>(turn_indices.size());
}

namespace {

// The probabilities (B,) within one bin of the best bin of facing log-probabilities
// (B, kFacingBins) and within one bin of the bin opposite it.
std::pair<at::Tensor, at::Tensor> NearBestAndOpposite(const at::Tensor& log_p) {
  const at::Tensor p = at::softmax(log_p, -1);
  const at::Tensor best = p.argmax(-1, true);
  return {ProbabilityNearBin(p, best),
          ProbabilityNearBin(p, (best + kFacingBins / 2).remainder(kFacingBins))};
}

}  // namespace

at::Tensor FacingProbabilityNear(const at::Tensor& facing_scores, const at::Tensor& cos_sin) {
  return ProbabilityNearBin(at::softmax(facing_scores, -1), FacingBin(cos_sin).unsqueeze(-1));
}

at::Tensor FacingIsAmbiguous(const at::Tensor& log_p) {
  const auto [at_best, opposite] = NearBestAndOpposite(log_p);
  return (opposite > kFacingOppositeRatio * at_best) | (at_best < kFacingMinConfidence);
}

at::Tensor OppositeFacingLogRatio(const at::Tensor& facing_log_p) {
  const auto [at_best, opposite] = NearBestAndOpposite(facing_log_p);
  return (opposite / at_best).log();
}

at::Tensor TurnByVotes(const at::Tensor& facing_log_p, const at::Tensor& gain) {
  const at::Tensor log_ratio = OppositeFacingLogRatio(facing_log_p);
  return (log_ratio >= std::log(kFacingOppositeRatio)) &
         (log_ratio + kFacingVoteWeight * gain > 0);
}

at::Tensor PoseTransferNetImpl::FacingLogitsOverTurns(const at::Tensor& points) {
  const at::Tensor two = FacingLogProbsOverTurns(points, {0, kFacingTurns / 2});
  const at::Tensor ambiguous = FacingIsAmbiguous(two);  // (B,)
  if (!ambiguous.any().item<bool>()) return two;
  // The other turns, for the ambiguous meshes only.
  const at::Tensor rows = ambiguous.nonzero().squeeze(1);
  std::vector<int64_t> others;
  for (int64_t t = 1; t < kFacingTurns; ++t) {
    if (t != kFacingTurns / 2) others.push_back(t);
  }
  const double n = static_cast<double>(others.size());
  const at::Tensor all =
      (two.index_select(0, rows) * 2 + FacingLogProbsOverTurns(points.index_select(0, rows), others) * n) /
      kFacingTurns;
  return two.index_copy(0, rows, all);
}

MeshAnalysis PoseTransferNetImpl::Analyze(const at::Tensor& points, const at::Tensor& facing,
                                          bool encode_points, const at::Tensor& samples,
                                          const at::Tensor& keypoints) {
  MeshAnalysis m;
  m.points = points;
  const bool own_encoder = options_.keypoint_neighbours > 0;
  // keypoint_readings_ readings of the surface, one after the other in `samples`; all
  // else reads the first.
  const int64_t readings =
      samples.defined() && own_encoder && !is_training() ? keypoint_readings_ : 1;
  TORCH_CHECK(!samples.defined() || samples.size(1) % readings == 0,
              "samples hold ", samples.size(1), " points, not ", readings, " equal readings");
  const at::Tensor first_samples =
      readings > 1 ? samples.narrow(1, 0, samples.size(1) / readings) : samples;
  const at::Tensor& read = samples.defined() ? first_samples : points;
  if (facing.defined() && !is_training()) {
    m.facing = facing;  // nothing to estimate
  } else if (keypoints.defined() && !is_training()) {
    m.facing = FacingFromJoints(tree_, keypoints);
  } else {
    m.facing_logits = is_training() ? FacingLogits(read) : FacingLogitsOverTurns(read);
    // The best bin, refined by the circular mean of it and its two neighbours.
    const at::Tensor centres =
        (at::arange(kFacingBins, points.options()) + 0.5) * (2 * M_PI / kFacingBins) - M_PI;
    const at::Tensor best = m.facing_logits.argmax(-1, true);  // (B, 1)
    const at::Tensor window = BinAndNeighbours(best);  // (B, 3)
    const at::Tensor p = at::softmax(m.facing_logits, -1).gather(1, window);
    const at::Tensor a = centres.index_select(0, window.flatten()).view(window.sizes());
    m.facing = at::stack({(p * a.cos()).sum(-1), (p * a.sin()).sum(-1)}, -1);
  }
  at::Tensor R, detector_reads;
  // What the detector reads of the whole first set (KeypointFeatures), made when first
  // needed: with keypoint subsets only the checks and given keypoints need it.
  std::optional<KeypointInputs> whole;
  auto in = [&]() -> const KeypointInputs& {
    if (!whole) whole = KeypointFeatures(detector_reads, m);
    return *whole;
  };
  // Turns the points by `turn` (B, 2) to face +Z (rows p R = (R^T p)^T), encodes them and
  // reads what the detector sees of them. (A detector without its own encoder reads the
  // shared encoding of `points`.)
  auto align = [&](const at::Tensor& turn) {
    R = YawRotation(turn);
    const at::Tensor aligned = at::matmul(points, R);
    if (encode_points || !own_encoder) {
      m.local = local_->forward(aligned);
      m.global = std::get<0>(global_->forward(EvenlySpaced(m.local, kPooledPoints)).max(1));
    }
    detector_reads = own_encoder && samples.defined() ? at::matmul(first_samples, R) : aligned;
    whole.reset();
    if (facing_check_head_) {
      m.facing_check = facing_check_head_->forward(in().global.detach()).squeeze(-1);
    }
  };
  align(facing.defined() ? facing : m.facing.detach());
  // An estimated facing that the check rejects is turned round (its rows only).
  if (facing_check_head_ && !is_training() && !facing.defined() && !keypoints.defined()) {
    const at::Tensor rejected = (m.facing_check < kFacingCheckThreshold).unsqueeze(-1);  // (B, 1)
    if (rejected.any().item<bool>()) {
      m.facing = at::where(rejected, -m.facing, m.facing);
      align(m.facing);
    }
  }
  // Without the learned check, the detector's votes may turn an estimate round; their
  // extra readings run only where the facing network finds the opposite plausible.
  if (facing_vote_check_ && !facing_check_head_ && own_encoder && !is_training() &&
      !facing.defined() && !keypoints.defined() &&
      (OppositeFacingLogRatio(m.facing_logits) >= std::log(kFacingOppositeRatio))
          .any()
          .item<bool>()) {
    const at::Tensor gain = AlignedVoteGain(detector_reads, m, in());
    const at::Tensor turn = TurnByVotes(m.facing_logits, gain);
    m.facing_vote_gain = at::where(turn, -gain, gain);  // antisymmetric: at the facing used
    if (turn.any().item<bool>()) {
      m.facing = at::where(turn.unsqueeze(-1), -m.facing, m.facing);
      align(m.facing);
    }
  }
  // With mirror_keypoints_, outside training, a symmetric detector with its own encoder
  // also reads the mirror image (x -> -x facing +Z: left and right swap) and the two
  // answers are averaged. The two run one after the other (as one batch of two they took
  // three times as long), and the mirror image has the same nearest neighbours.
  // With more than one reading, or subsets, each is read so and the answers are averaged
  // (one after the other too: as one batch they took longer).
  std::vector<at::Tensor> subset_globals;  // of the first set's subsets
  if (keypoints.defined()) {
    m.keypoints = keypoints;
  } else {
    auto detect = [&](const at::Tensor& reads, const KeypointInputs& reading) {
      auto [detected, coarse] = DetectAlignedKeypoints(reading);
      if (mirror_keypoints_ && !is_training() && own_encoder && !mirror_.empty()) {
        const at::Tensor flip = at::tensor({-1.0f, 1.0f, 1.0f}, points.options());
        const at::Tensor partner =
            at::tensor(mirror_, at::TensorOptions(at::kLong).device(points.device()));
        const auto [seen, seen_coarse] =
            DetectAlignedKeypoints(KeypointFeatures(reads * flip, m, reading.neighbours));
        auto average = [&](const at::Tensor& plain, const at::Tensor& of_mirror) {
          return (plain + (of_mirror * flip).index_select(1, partner)) * 0.5;
        };
        detected = average(detected, seen);
        if (coarse.defined()) coarse = average(coarse, seen_coarse);
      }
      return std::make_pair(detected, coarse);
    };
    const int64_t subsets = own_encoder && !is_training() ? keypoint_subsets_ : 1;
    const int64_t size = first_samples.defined() ? first_samples.size(1) : 0;
    at::Tensor detected, coarse;
    int64_t answers = 0;
    auto add = [&](const std::pair<at::Tensor, at::Tensor>& answer) {
      ++answers;
      detected = detected.defined() ? detected + answer.first : answer.first;
      if (answer.second.defined()) {
        coarse = coarse.defined() ? coarse + answer.second : answer.second;
      }
    };
    for (int64_t r = 0; r < readings; ++r) {
      const at::Tensor reads =
          r == 0 ? detector_reads : at::matmul(samples.narrow(1, r * size, size), R);
      // Interleaved subsets of the points the detector reads of the whole set, where each
      // has more points than the detector's neighbours.
      const at::Tensor voters = EvenlySpaced(reads, kKeypointPoints);
      if (subsets == 1 || voters.size(1) / subsets <= options_.keypoint_neighbours) {
        add(detect(reads, r == 0 ? in() : KeypointFeatures(reads, m)));
        continue;
      }
      for (int64_t j = 0; j < subsets; ++j) {
        const at::Tensor subset = voters.index_select(
            1, at::arange(j, voters.size(1), subsets, at::TensorOptions(at::kLong)
                                                          .device(points.device())));
        const KeypointInputs reading = KeypointFeatures(subset, m);
        if (r == 0) subset_globals.push_back(reading.global);
        add(detect(subset, reading));
      }
    }
    if (answers > 1) {
      detected = detected / static_cast<double>(answers);
      if (coarse.defined()) coarse = coarse / static_cast<double>(answers);
    }
    // Back to the input's orientation: rows k R^T.
    const at::Tensor to_input = R.transpose(-1, -2);
    m.keypoints = at::matmul(detected, to_input);
    if (coarse.defined()) m.coarse_keypoints = at::matmul(coarse, to_input);
  }
  // Where the first set was read as subsets, the twist reads the mean of their global
  // features (instead of one more encoding of the whole set).
  m.twist_global =
      subset_globals.empty() ? in().global : at::stack(subset_globals, 0).mean(0);
  m.twist = Twist(m.twist_global, m.keypoints);
  return m;
}

at::Tensor PoseTransferNetImpl::CropRefinedKeypoints(const at::Tensor& dense,
                                                     const at::Tensor& keypoints,
                                                     const at::Tensor& facing) {
  TORCH_CHECK(keypoint_crop_head_, "CropRefinedKeypoints needs options().keypoint_crops");
  const int64_t b = keypoints.size(0), k = tree_.num_joints();
  const at::Tensor R = YawRotation(facing);  // rows p R face +Z
  const at::Tensor aligned = at::matmul(dense, R);
  const at::Tensor centres = at::matmul(keypoints, R);  // (B, K, 3)
  // Each crop's points relative to its centre, x 10 (a crop is about 0.1 across), max-
  // pooled through its MLP: (B, K, 2 l).
  auto crop = [&](const at::Tensor& from, torch::nn::Sequential& mlp) {
    const at::Tensor near = NearestToCentres(from, centres, kCropPoints);  // (B, K, m)
    const int64_t m = near.size(-1);
    const at::Tensor taken =
        from.gather(1, near.flatten(1).unsqueeze(-1).expand({-1, -1, 3})).view({b, k, m, 3});
    return std::get<0>(mlp->forward((taken - centres.unsqueeze(2)) * 10.0).max(2));
  };
  const at::Tensor near = crop(aligned, keypoint_crop_near_);
  const at::Tensor wide = crop(EvenlySpaced(aligned, kCropWideSamples), keypoint_crop_wide_);
  // Which joint each crop is of, and the other keypoints' offsets from it (x 10, clamped
  // to +-2 as the second detector stage reads them).
  const at::Tensor which = at::eye(k, keypoints.options()).unsqueeze(0).expand({b, k, k});
  const at::Tensor others =
      ((centres.unsqueeze(1) - centres.unsqueeze(2)) * 10.0).clamp(-2.0, 2.0).flatten(2);
  const at::Tensor offset =
      keypoint_crop_head_->forward(at::cat({near, wide, which, others}, -1)) * 0.1;
  return at::matmul(centres + offset, R.transpose(-1, -2));
}

at::Tensor PoseTransferNetImpl::Twist(const at::Tensor& global, const at::Tensor& keypoints) {
  const at::Tensor relative = (keypoints - keypoints.select(1, 0).unsqueeze(1)).flatten(1);
  return twist_head_->forward(at::cat({global, relative}, -1))
      .view({keypoints.size(0), tree_.num_joints(), 2});
}

at::Tensor PoseTransferNetImpl::VoteEntropy(const KeypointInputs& in) {
  const int64_t b = in.points.size(0), n = in.points.size(1), k = tree_.num_joints();
  const at::Tensor scores =
      ForwardWithMeshFeatures(keypoint_head_, {in.features, in.global}).view({b, n, k, 4});
  const at::Tensor log_w = at::log_softmax(scores.select(-1, 0), /*dim=*/1);  // (B, N, K)
  return -(log_w.exp() * log_w).sum(1).mean(-1);
}

at::Tensor PoseTransferNetImpl::AlignedVoteGain(const at::Tensor& aligned,
                                                const MeshAnalysis& shared,
                                                const KeypointInputs& in) {
  // Turned by pi about +Y: x, z -> -x, -z; the mirror: x -> -x. Neither changes which
  // points are nearest to which, so all four readings share the voters' neighbours. They
  // run one after the other (as one batch of three they took twice as long).
  const at::Tensor turned = aligned * at::tensor({-1.0f, 1.0f, -1.0f}, aligned.options());
  const at::Tensor mirror = at::tensor({-1.0f, 1.0f, 1.0f}, aligned.options());
  auto entropy = [&](const at::Tensor& reads) {
    return VoteEntropy(KeypointFeatures(reads, shared, in.neighbours));
  };
  const at::Tensor plain = VoteEntropy(in) - entropy(turned);
  const at::Tensor mirrored = entropy(aligned * mirror) - entropy(turned * mirror);
  return (plain + mirrored) * 0.5;
}

at::Tensor PoseTransferNetImpl::FacingVoteGain(const at::Tensor& points, const at::Tensor& facing,
                                               const at::Tensor& samples) {
  TORCH_CHECK(options_.keypoint_neighbours > 0,
              "FacingVoteGain needs the detector's own encoder (keypoint_neighbours > 0)");
  const at::Tensor aligned = at::matmul(samples.defined() ? samples : points, YawRotation(facing));
  const MeshAnalysis shared;  // the detector's own encoder reads nothing of it
  return AlignedVoteGain(aligned, shared, KeypointFeatures(aligned, shared));
}

std::pair<at::Tensor, at::Tensor> PoseTransferNetImpl::DetectAlignedKeypoints(
    const KeypointInputs& in) {
  const int64_t b = in.points.size(0), n = in.points.size(1), k = tree_.num_joints();
  const at::Tensor head =
      ForwardWithMeshFeatures(keypoint_head_, {in.features, in.global}).view({b, n, k, 4});
  // Each keypoint is a soft-argmax over the points, each point voting with an offset.
  const at::Tensor coarse = SoftVote(head, in.points.unsqueeze(2));  // (B, K, 3)
  if (!keypoint_refine_head_) return {coarse, at::Tensor()};
  // Each point's offsets to the first stage's keypoints (B, N, 3 K), x 10 and clamped
  // to +-2: precise near the point, a direction beyond 0.2 (canonical units).
  const at::Tensor relation =
      ((coarse.detach().unsqueeze(1) - in.points.unsqueeze(2)) * 10.0).clamp(-2.0, 2.0).flatten(2);
  // The points vote again, with offsets from the first stage's keypoints.
  const at::Tensor refined = SoftVote(
      ForwardWithMeshFeatures(keypoint_refine_head_, {in.features, relation, in.global})
          .view({b, n, k, 4}),
      coarse.unsqueeze(1));
  return {refined, coarse};
}

PoseTransferNetImpl::KeypointInputs PoseTransferNetImpl::KeypointFeatures(
    const at::Tensor& aligned, const MeshAnalysis& shared, const at::Tensor& neighbours) {
  if (options_.keypoint_neighbours == 0) return {aligned, shared.local, shared.global};
  const at::Tensor p = EvenlySpaced(aligned, kKeypointPoints);
  at::Tensor found = neighbours;
  at::Tensor features = std::get<0>(
      keypoint_edges_->forward(EdgeInputs(p, options_.keypoint_neighbours, &found)).max(2));
  const int64_t k = std::min<int64_t>(options_.keypoint_neighbours, p.size(1) - 1);
  for (torch::nn::Sequential& layer : keypoint_context_) {
    // Each voter's nearest in feature space: points of the same kind of part, wherever on
    // the body (DGCNN's dynamic graph), with their offsets in space.
    const at::Tensor near = FeatureNeighbours(features, k);
    const at::Tensor f = features.unsqueeze(2).expand({-1, -1, k, -1});
    const at::Tensor inputs = at::cat(
        {f, GatherNeighbours(features, near) - f, NeighbourOffsets(p, near) * 10.0}, -1);
    features = features + std::get<0>(layer->forward(inputs).max(2));
  }
  const at::Tensor global =
      std::get<0>(keypoint_encoder_->forward(at::cat({p, features}, -1)).max(1));
  return {p, features, global, found};
}

at::Tensor PoseTransferNetImpl::Skin(const MeshAnalysis& mesh) {
  const at::Tensor distances = BoneDistances(tree_, mesh.points, mesh.keypoints);
  return at::softmax(
      ForwardWithMeshFeatures(skin_head_, {mesh.local, mesh.global, distances * 10.0}), -1);
}

MeshAnalysis PoseTransferNetImpl::PooledSubset(const MeshAnalysis& mesh) {
  MeshAnalysis subset = mesh;
  subset.points = EvenlySpaced(mesh.points, kPooledPoints);
  if (mesh.local.defined()) {
    subset.local = EvenlySpaced(mesh.local, kPooledPoints);
  } else {
    // As Analyze encodes: the points turned to face +Z by the facing it used (all of them
    // turned, as there, so that the numbers are the same).
    subset.local = local_->forward(
        EvenlySpaced(at::matmul(mesh.points, YawRotation(mesh.facing)), kPooledPoints));
    subset.global = std::get<0>(global_->forward(subset.local).max(1));
  }
  return subset;
}

at::Tensor PoseTransferNetImpl::Refine(const MeshAnalysis& source, const at::Tensor& coarse) {
  // The coarse shape's own global feature tells the refiner which pose it is in.
  const at::Tensor coarse_global = std::get<0>(
      global_->forward(local_->forward(EvenlySpaced(coarse, kPooledPoints))).max(1));
  const at::Tensor offsets = ForwardWithMeshFeatures(
      refine_head_, {coarse, source.points, source.local, source.global, coarse_global});
  // Every loss reads the result centred or canonicalised, so nothing holds the refiner to
  // a mesh's place, and trained ones moved whole results by about their own size. Without
  // the mean offset the result stays where FK stands it (the source's root), and the
  // losses are the same.
  return offsets - offsets.mean(1, /*keepdim=*/true);
}

}  // namespace posetransfer::pipeline
