#include "pipeline/inference/pose_transfer_runner.h"

#include <thread>

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <torch/nn.h>

#include "absl/strings/str_cat.h"
#include "pipeline/common/status_macros.h"
#include "pipeline/kinematics/tensor_convert.h"
#include "pipeline/model/model_repository.h"
#include "pipeline/model/transfer.h"

namespace posetransfer::pipeline {
namespace {

// The networks run in float; conversions go through the shared double helpers.
at::Tensor PointsTensor(const Vertices& V) { return JointsToTensor(V).to(at::kFloat); }

Vertices ToVertices(const at::Tensor& t) { return TensorToMatrix(t).cast<float>(); }

std::vector<Eigen::Matrix3d> ToRotations(const at::Tensor& R) {
  const at::Tensor c = R.to(at::kDouble).contiguous().view({-1, 3, 3});
  std::vector<Eigen::Matrix3d> out(static_cast<size_t>(c.size(0)));
  for (size_t j = 0; j < out.size(); ++j) {
    out[j] = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(
        c[static_cast<int64_t>(j)].data_ptr<double>());
  }
  return out;
}

}  // namespace

struct PoseTransferRunner::State {
  LoadedModel model;
  RunnerOptions options;
};

PoseTransferRunner::PoseTransferRunner(std::unique_ptr<State> state) : state_(std::move(state)) {}
PoseTransferRunner::~PoseTransferRunner() = default;

const std::string& PoseTransferRunner::tree() const { return state_->model.tree; }
const std::string& PoseTransferRunner::manifest_json() const {
  return state_->model.manifest_json;
}

absl::StatusOr<std::unique_ptr<PoseTransferRunner>> PoseTransferRunner::Load(
    const std::string& directory, const RunnerOptions& options) {
  auto state = std::make_unique<State>();
  state->options = options;
  PT_ASSIGN_OR_RETURN(state->model, LoadModelVersion(directory));
  at::set_num_threads(options.threads > 0
                          ? options.threads
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  return std::unique_ptr<PoseTransferRunner>(new PoseTransferRunner(std::move(state)));
}

absl::StatusOr<RunnerResult> TransferWithNetwork(PoseTransferNet& net, const Mesh& source,
                                                 const Mesh& target,
                                                 const TransferOptions& options,
                                                 const MeshLimits& limits) {
  PT_RETURN_IF_ERROR(source.Validate(limits));
  PT_RETURN_IF_ERROR(target.Validate(limits));
  PT_ASSIGN_OR_RETURN(const CanonicalFrame source_frame,
                      FitCanonicalFrame(source.V, options.source_up));
  PT_ASSIGN_OR_RETURN(const CanonicalFrame target_frame,
                      FitCanonicalFrame(target.V, options.target_up));
  try {
    torch::NoGradGuard no_grad;
    const MeshAnalysis s = net->Analyze(PointsTensor(ToCanonical(source.V, source_frame)));
    const MeshAnalysis t = net->Analyze(PointsTensor(ToCanonical(target.V, target_frame)));
    const TransferResult r =
        TransferPose(net, s, t, at::Tensor(), options.keep_source_orientation);
    RunnerResult out;
    out.V = FromCanonical(ToVertices(r.refined), source_frame);
    if (!out.V.allFinite()) return absl::InternalError("the model produced non-finite vertices");
    const at::Tensor w = r.weights.squeeze(0).contiguous();
    out.weights = Eigen::Map<const AttributeValues>(w.data_ptr<float>(), w.size(0), w.size(1));
    out.source_keypoints = FromCanonical(ToVertices(s.keypoints), source_frame).cast<double>();
    out.target_keypoints = FromCanonical(ToVertices(t.keypoints), target_frame).cast<double>();
    out.result_keypoints = FromCanonical(ToVertices(r.joints), source_frame).cast<double>();
    out.local_rotations = ToRotations(r.local_rotations);
    out.global_rotations = ToRotations(r.global_rotations);
    return out;
  } catch (const c10::Error& e) {
    return absl::InternalError(absl::StrCat("transfer failed: ", e.what_without_backtrace()));
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("transfer failed: ", e.what()));
  }
}

absl::StatusOr<RunnerResult> PoseTransferRunner::Transfer(const Mesh& source, const Mesh& target,
                                                          const TransferOptions& options) const {
  PoseTransferNet net = state_->model.net;
  return TransferWithNetwork(net, source, target, options, state_->options.limits);
}

}  // namespace posetransfer::pipeline
