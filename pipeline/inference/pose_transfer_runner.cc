#include "pipeline/inference/pose_transfer_runner.h"

#include <cmath>
#include <utility>

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <torch/nn.h>

#include "absl/strings/str_cat.h"
#include "pipeline/common/cpu_count.h"
#include "pipeline/common/heap_tuning.h"
#include "pipeline/common/status_macros.h"
#include "pipeline/geometry/surface_samples.h"
#include "pipeline/geometry/vertex_normals.h"
#include "pipeline/inference/transfer_with_network.h"
#include "pipeline/kinematics/tensor_convert.h"
#include "pipeline/model/bone_side_check.h"
#include "pipeline/model/facing_overlay.h"
#include "pipeline/model/joint_placement.h"
#include "pipeline/model/model_repository.h"
#include "pipeline/model/surface_fit.h"
#include "pipeline/model/transfer.h"
#include "pipeline/skeleton/standard_trees.h"

namespace posetransfer::pipeline {

class MeshAnalysisHandle {
 public:
  MeshAnalysisHandle(MeshAnalysis analysis, at::Tensor weights, CanonicalFrame frame,
                     FacingReport facing, NetworkInputs inputs, bool keypoints_given)
      : analysis(std::move(analysis)),
        weights(std::move(weights)),
        frame(std::move(frame)),
        facing(std::move(facing)),
        inputs(std::move(inputs)),
        keypoints_given(keypoints_given) {}
  const MeshAnalysis analysis;  // canonical frame, batch of one
  const at::Tensor weights;     // (1, N, K); undefined for AnalysisRole::kTarget
  const CanonicalFrame frame;
  const FacingReport facing;
  // What the networks read (canonical frame), kept where the facing was estimated so
  // that a transfer can read the mesh turned round (the overlay check); else undefined.
  const NetworkInputs inputs;
  const bool keypoints_given;  // the keypoints are the caller's, not detected
};

namespace {

// The networks run in float; conversions go through the shared double helpers.
at::Tensor PointsTensor(const Vertices& V) { return JointsToTensor(V).to(at::kFloat); }

Vertices ToVertices(const at::Tensor& t) { return TensorToMatrix(t).cast<float>(); }

AttributeValues ToWeights(const at::Tensor& t) {
  const at::Tensor w = t.squeeze(0).contiguous();
  return Eigen::Map<const AttributeValues>(w.data_ptr<float>(), w.size(0), w.size(1));
}

std::vector<Eigen::Matrix3d> ToRotations(const at::Tensor& R) {
  const at::Tensor c = R.to(at::kDouble).contiguous().view({-1, 3, 3});
  std::vector<Eigen::Matrix3d> out(static_cast<size_t>(c.size(0)));
  for (size_t j = 0; j < out.size(); ++j) {
    out[j] = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(
        c[static_cast<int64_t>(j)].data_ptr<double>());
  }
  return out;
}

// Runs `f`, turning any exception LibTorch throws into Internal.
template <typename F>
auto CatchTorch(const char* what, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const c10::Error& e) {
    return absl::InternalError(absl::StrCat(what, " failed: ", e.what_without_backtrace()));
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat(what, " failed: ", e.what()));
  }
}

}  // namespace

namespace {

// The surface fit of `steps` steps.
SurfaceFitOptions FitOptions(int steps) {
  SurfaceFitOptions fit;
  fit.steps = steps;
  return fit;
}

// InvalidArgument naming `what` unless -1 (the default) <= steps <= kMaxSurfaceFitSteps.
absl::Status ValidateFitSteps(const char* what, int steps) {
  if (steps >= -1 && steps <= kMaxSurfaceFitSteps) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat(what, " ", steps, ": give 0 (no fit) to ",
                                                 kMaxSurfaceFitSteps, ", or -1 for the default (",
                                                 kDefaultSurfaceFitSteps, ")"));
}

// Whether models of skeleton `tree` take the surface fit. Measured: 30 steps took the
// quadruped list from 14.95 to 52.61 (docs/learned-pipeline.md).
bool TakesSurfaceFit(const std::string& tree) { return tree == Humanoid24Tree().name(); }

// The surface fit's steps in a transfer to `target`: those `options` ask for, else (-1)
// the network's default where the model takes the fit and `target`'s keypoints were
// detected.
int FitSteps(const PoseTransferNet& net, const MeshAnalysisHandle& target,
             const TransferOptions& options) {
  if (options.fit_steps >= 0) return options.fit_steps;
  if (!TakesSurfaceFit(net->tree().name()) || target.keypoints_given) return 0;
  return net->default_fit_steps();
}

// The facing `m` was analysed with, in the mesh's frame (rows p_canonical = R p: a
// direction d is R^T d_canonical), and where it came from.
FacingReport ReportFacing(const MeshAnalysis& m, const CanonicalFrame& frame, bool given) {
  FacingReport report;
  const double c = m.facing[0][0].item<double>(), s = m.facing[0][1].item<double>();
  // R_y(yaw) (0, 0, 1) = (sin, 0, cos).
  report.forward = (frame.rotation.transpose() * Eigen::Vector3d(s, 0.0, c)).normalized();
  if (given) {
    report.origin = FacingReport::Origin::kGiven;
  } else if (!m.facing_logits.defined()) {
    report.origin = FacingReport::Origin::kFromKeypoints;
  } else {
    report.probability = FacingProbabilityNear(m.facing_logits, m.facing).item<double>();
    report.opposite = FacingProbabilityNear(m.facing_logits, -m.facing).item<double>();
  }
  return report;
}

// Given weights (V by K) as the (1, V, K) tensor the transfer reads, each row renormalised.
at::Tensor WeightsTensor(const AttributeValues& weights) {
  const at::Tensor w =
      at::from_blob(const_cast<float*>(weights.data()), {1, weights.rows(), weights.cols()},
                    at::kFloat)
          .clone();
  return w / w.sum(-1, true);
}

// The networks' reading of canonical inputs with `facing` (undefined: estimated) and
// `given` keypoints (undefined: detected, placed from the weights, then corrected by the
// crop refiner where the inputs have dense samples).
MeshAnalysis AnalyzeInputs(PoseTransferNet& net, const NetworkInputs& in,
                           const at::Tensor& facing, bool source, const at::Tensor& given) {
  MeshAnalysis m = net->Analyze(in.points, facing, source, in.samples, given);
  if (given.defined()) return m;
  PlaceAndRefineKeypoints(*net, m, in.dense);
  if (in.dense.defined()) m.twist = net->Twist(m.twist_global, m.keypoints);
  return m;
}

// The target's facing a half turn round: the report's direction turned, its probabilities
// exchanged (the opposite above the probability says the estimate was turned).
FacingReport TurnedRound(FacingReport facing) {
  facing.forward = -facing.forward;
  std::swap(facing.probability, facing.opposite);
  return facing;
}

// The overlay check (pipeline/model/facing_overlay.h): where the target's estimated
// facing may be a half turn off, the target read turned round (into `turned`) if the
// source posed by that reading lies closer over the target's surface by enough to
// outweigh the facing network's and the vote check's odds. Returns whether it did.
bool TurnTargetByOverlay(PoseTransferNet& net, const MeshAnalysisHandle& source,
                         const MeshAnalysisHandle& target, MeshAnalysis& turned) {
  if (!net->facing_overlay_check() || !target.inputs.points.defined()) return false;
  if (!OverlayCheckPlausible(target.facing.probability, target.facing.opposite)) return false;
  turned = AnalyzeInputs(net, target.inputs, -target.analysis.facing, /*source=*/false, {});
  auto distance = [&](const MeshAnalysis& read) {
    return PosedOverlayDistance(net, source.analysis, source.weights, read);
  };
  const at::Tensor& gain = target.analysis.facing_vote_gain;
  const double log_odds = HalfTurnLogOdds(target.facing.probability, target.facing.opposite,
                                          gain.defined() ? gain.item<double>() : 0.0);
  return TurnByOverlay(log_odds, distance(target.analysis), distance(turned));
}

}  // namespace

int DefaultKeypointSubsets(const std::string& tree) {
  return tree == Humanoid24Tree().name() ? 2 : 1;
}

absl::Status ValidateTransferOptions(const TransferOptions& options, const std::string& tree) {
  PT_RETURN_IF_ERROR(ValidateFitSteps("surface fit steps", options.fit_steps));
  if (options.fit_steps > 0 && !TakesSurfaceFit(tree)) {
    return absl::FailedPreconditionError(absl::StrCat(
        "the surface fit (fit_steps) makes ", tree,
        " results worse, so only humanoid models take it: ask without fit_steps"));
  }
  return absl::OkStatus();
}

NetworkInputs CanonicalInputs(const PoseTransferNet& net, const Mesh& mesh,
                              const CanonicalFrame& frame) {
  NetworkInputs in;
  const Vertices canonical = ToCanonical(mesh.V, frame);
  in.points = PointsTensor(canonical);
  const bool dense = net->options().keypoint_crops && net->keypoint_crop_rounds() > 0;
  if (net->options().surface_samples == 0 && !dense) return in;
  // Every sampling below takes the triangles in the same order, sorted once.
  const SurfaceOrder order = OrderSurface(canonical, mesh.F);
  if (net->options().surface_samples > 0) {
    // The detector's readings, one after the other (PoseTransferNetImpl::Analyze).
    std::vector<at::Tensor> readings;
    for (int r = 0; r < net->keypoint_readings(); ++r) {
      readings.push_back(PointsTensor(
          SurfaceSamples(canonical, mesh.F, order, net->options().surface_samples, r)));
    }
    in.samples = at::cat(readings, 1);
  }
  if (dense) in.dense = PointsTensor(SurfaceSamples(canonical, mesh.F, order, kCropSamples));
  return in;
}

absl::StatusOr<AnalysisResult> AnalyzeWithNetwork(PoseTransferNet& net, const Mesh& mesh,
                                                  const MeshOrientation& orientation,
                                                  AnalysisRole role, const MeshLimits& limits,
                                                  const Keypoints* keypoints,
                                                  const AttributeValues* weights_given) {
  PT_RETURN_IF_ERROR(mesh.Validate(limits));
  const int64_t joints = net->tree().num_joints();
  if (weights_given != nullptr) {
    if (role != AnalysisRole::kSource) {
      return absl::InvalidArgumentError(
          "given skinning weights are a source's: analyse the mesh as AnalysisRole::kSource");
    }
    PT_RETURN_IF_ERROR(ValidateGivenWeights(*weights_given, mesh.num_vertices(), joints));
  }
  if (keypoints != nullptr) {
    PT_RETURN_IF_ERROR(ValidateGivenKeypoints(*keypoints, joints, net->tree().name()));
  }
  PT_ASSIGN_OR_RETURN(CanonicalFrame frame, FitCanonicalFrame(mesh.V, orientation.up));
  std::optional<Eigen::Vector2d> yaw;
  if (orientation.forward.has_value()) {
    PT_ASSIGN_OR_RETURN(yaw, ForwardYaw(orientation));
  }
  return CatchTorch("analysis", [&]() -> absl::StatusOr<AnalysisResult> {
    torch::NoGradGuard no_grad;
    at::Tensor facing;  // undefined: estimated
    if (yaw.has_value()) {
      facing = at::tensor({static_cast<float>(yaw->x()), static_cast<float>(yaw->y())}).view({1, 2});
    }
    const bool source = role == AnalysisRole::kSource;
    const NetworkInputs in = CanonicalInputs(net, mesh, frame);
    at::Tensor given;  // undefined: detected
    if (keypoints != nullptr) {
      given = PointsTensor(ToCanonical(keypoints->cast<float>(), frame));
    }
    MeshAnalysis m = AnalyzeInputs(net, in, facing, source, given);
    at::Tensor weights;
    AnalysisResult out;
    out.keypoints = FromCanonical(ToVertices(m.keypoints), frame).cast<double>();
    if (source) {
      if (weights_given != nullptr) {
        weights = WeightsTensor(*weights_given);
      } else {
        weights = net->Skin(m);
        if (net->bone_side_check()) {
          const at::Tensor normals =
              PointsTensor(OutwardVertexNormals(ToCanonical(mesh.V, frame), mesh.F));
          weights = CheckBoneSides(net->tree(), m.points, normals, m.keypoints, weights);
        }
      }
      out.weights = ToWeights(weights);
    }
    if (!out.keypoints.allFinite() || !out.weights.allFinite()) {
      return absl::InternalError("the model produced non-finite keypoints or weights");
    }
    out.facing = ReportFacing(m, frame, yaw.has_value());
    const bool estimated = out.facing.origin == FacingReport::Origin::kEstimated;
    out.analysis = std::make_shared<const MeshAnalysisHandle>(
        std::move(m), std::move(weights), std::move(frame), out.facing,
        estimated ? in : NetworkInputs{}, keypoints != nullptr);
    return out;
  });
}

absl::StatusOr<RunnerResult> TransferWithNetwork(PoseTransferNet& net,
                                                 const MeshAnalysisHandle& source,
                                                 const MeshAnalysisHandle& target,
                                                 const TransferOptions& options) {
  if (!source.weights.defined()) {
    return absl::FailedPreconditionError(
        "the source was analysed as a target only (AnalysisRole::kTarget): analyse it as a source");
  }
  PT_RETURN_IF_ERROR(ValidateTransferOptions(options, net->tree().name()));
  return CatchTorch("transfer", [&]() -> absl::StatusOr<RunnerResult> {
    torch::NoGradGuard no_grad;
    MeshAnalysis turned;
    const bool turn = TurnTargetByOverlay(net, source, target, turned);
    const MeshAnalysis& read = turn ? turned : target.analysis;
    MeshAnalysis fitted = read;
    if (const int steps = FitSteps(net, target, options); steps > 0) {
      fitted.keypoints =
          FitTargetKeypoints(net->tree(), source.analysis, source.weights, read,
                             {options.keep_source_orientation, net->twist_references()},
                             FitOptions(steps));
    }
    const TransferResult r = TransferPose(net, source.analysis, fitted, source.weights,
                                          options.keep_source_orientation);
    RunnerResult out;
    out.V = FromCanonical(ToVertices(r.refined), source.frame);
    if (!out.V.allFinite()) return absl::InternalError("the model produced non-finite vertices");
    out.weights = ToWeights(r.weights);
    out.source_keypoints =
        FromCanonical(ToVertices(source.analysis.keypoints), source.frame).cast<double>();
    out.target_keypoints =
        FromCanonical(ToVertices(fitted.keypoints), target.frame).cast<double>();
    out.result_keypoints = FromCanonical(ToVertices(r.joints), source.frame).cast<double>();
    out.local_rotations = ToRotations(r.local_rotations);
    out.global_rotations = ToRotations(r.global_rotations);
    out.target_facing = turn ? TurnedRound(target.facing) : target.facing;
    return out;
  });
}

absl::StatusOr<RunnerResult> TransferWithNetwork(PoseTransferNet& net, const Mesh& source,
                                                 const Mesh& target,
                                                 const TransferOptions& options,
                                                 const MeshLimits& limits,
                                                 const MeshOrientation& orientation) {
  PT_ASSIGN_OR_RETURN(const AnalysisResult s, AnalyzeWithNetwork(net, source, orientation,
                                                                  AnalysisRole::kSource, limits));
  PT_ASSIGN_OR_RETURN(const AnalysisResult t, AnalyzeWithNetwork(net, target, orientation,
                                                                  AnalysisRole::kTarget, limits));
  return TransferWithNetwork(net, *s.analysis, *t.analysis, options);
}

struct PoseTransferRunner::State {
  LoadedModel model;
  RunnerOptions options;
  std::vector<std::string> joint_names;
  std::vector<int> joint_parents;
};

PoseTransferRunner::PoseTransferRunner(std::unique_ptr<State> state) : state_(std::move(state)) {}
PoseTransferRunner::~PoseTransferRunner() = default;

const std::string& PoseTransferRunner::tree() const { return state_->model.tree; }
const std::vector<std::string>& PoseTransferRunner::joint_names() const {
  return state_->joint_names;
}
const std::vector<int>& PoseTransferRunner::joint_parents() const {
  return state_->joint_parents;
}
const std::string& PoseTransferRunner::manifest_json() const {
  return state_->model.manifest_json;
}

absl::Status ValidateRunnerOptions(const RunnerOptions& options) {
  if (options.keypoint_readings < 1 || options.keypoint_readings > kMaxKeypointReadings) {
    return absl::InvalidArgumentError(absl::StrCat("keypoint_readings ", options.keypoint_readings,
                                                   ": give 1 to ", kMaxKeypointReadings));
  }
  if (options.keypoint_subsets != -1 &&
      (options.keypoint_subsets < 1 || options.keypoint_subsets > kMaxKeypointSubsets)) {
    return absl::InvalidArgumentError(
        absl::StrCat("keypoint_subsets ", options.keypoint_subsets, ": give 1 to ",
                     kMaxKeypointSubsets, ", or -1 for the model's default"));
  }
  if (options.joint_placement_rounds < -1 ||
      options.joint_placement_rounds > kMaxJointPlacementRounds) {
    return absl::InvalidArgumentError(
        absl::StrCat("joint_placement_rounds ", options.joint_placement_rounds,
                     ": give 0 (none) to ", kMaxJointPlacementRounds, ", or -1 for the default (",
                     kDefaultJointPlacementRounds, ")"));
  }
  if (options.keypoint_crop_rounds < -1 ||
      options.keypoint_crop_rounds > kMaxKeypointCropRounds) {
    return absl::InvalidArgumentError(
        absl::StrCat("keypoint_crop_rounds ", options.keypoint_crop_rounds, ": give 0 (none) to ",
                     kMaxKeypointCropRounds, ", or -1 for the default (",
                     kDefaultKeypointCropRounds, ")"));
  }
  return ValidateFitSteps("fit_steps", options.fit_steps);
}

absl::StatusOr<std::unique_ptr<PoseTransferRunner>> PoseTransferRunner::Load(
    const std::string& directory, const RunnerOptions& options) {
  PT_RETURN_IF_ERROR(ValidateRunnerOptions(options));
  auto state = std::make_unique<State>();
  state->options = options;
  PT_ASSIGN_OR_RETURN(state->model, LoadModelVersion(directory));
  state->model.net->set_mirror_keypoints(options.mirror_keypoints);
  state->model.net->set_keypoint_readings(options.keypoint_readings);
  state->model.net->set_keypoint_subsets(options.keypoint_subsets >= 1
                                             ? options.keypoint_subsets
                                             : DefaultKeypointSubsets(state->model.net->tree().name()));
  state->model.net->set_facing_vote_check(options.facing_vote_check);
  state->model.net->set_skeleton_twist(options.skeleton_twist);
  state->model.net->set_facing_overlay_check(options.facing_overlay_check);
  state->model.net->set_bone_side_check(options.bone_side_check);
  if (options.joint_placement_rounds >= 0) {
    state->model.net->set_joint_placement_rounds(options.joint_placement_rounds);
  }
  if (options.keypoint_crop_rounds >= 0) {
    state->model.net->set_keypoint_crop_rounds(options.keypoint_crop_rounds);
  }
  if (options.fit_steps >= 0) state->model.net->set_default_fit_steps(options.fit_steps);
  state->joint_names = state->model.net->tree().joint_names();
  state->joint_parents = state->model.net->tree().parents();
  at::set_num_threads(options.threads > 0 ? options.threads : UsableCpuCount());
  // The networks' layers allocate and free megabytes each; glibc's defaults hand them back
  // to the kernel and fault them in again (about 15% of an analysis's profile here).
  KeepFreedMemoryForReuse();
  return std::unique_ptr<PoseTransferRunner>(new PoseTransferRunner(std::move(state)));
}

absl::StatusOr<AnalysisResult> PoseTransferRunner::Analyze(const Mesh& mesh,
                                                           const MeshOrientation& orientation,
                                                           AnalysisRole role,
                                                           const Keypoints* keypoints,
                                                           const AttributeValues* weights) const {
  PoseTransferNet net = state_->model.net;
  return AnalyzeWithNetwork(net, mesh, orientation, role, state_->options.limits, keypoints,
                            weights);
}

absl::StatusOr<RunnerResult> PoseTransferRunner::Transfer(const MeshAnalysisHandle& source,
                                                          const MeshAnalysisHandle& target,
                                                          const TransferOptions& options) const {
  PoseTransferNet net = state_->model.net;
  return TransferWithNetwork(net, source, target, options);
}

absl::StatusOr<RunnerResult> PoseTransferRunner::Transfer(const Mesh& source, const Mesh& target,
                                                          const TransferOptions& options,
                                                          const MeshOrientation& orientation) const {
  PoseTransferNet net = state_->model.net;
  return TransferWithNetwork(net, source, target, options, state_->options.limits, orientation);
}

}  // namespace posetransfer::pipeline
