#include "server/request_handler.h"

#include <algorithm>
#include <numeric>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "pipeline/codec/draco_codec.h"
#include "pipeline/common/status_macros.h"
#include "server/request_decoding.h"
#include "server/status_conversion.h"

namespace posetransfer::server {
namespace {

using pipeline::AnalysisResult;
using pipeline::AnalysisRole;

double MillisSince(absl::Time start) { return absl::ToDoubleMilliseconds(absl::Now() - start); }

void FillWeights(const pipeline::AttributeValues& W, const std::vector<std::string>& names,
                 const OutputFormat& format, v1::SkinningWeights& out) {
  if (format.weights == v1::WEIGHTS_FORMAT_NONE) return;
  const int64_t n = W.rows(), k = W.cols();
  for (const std::string& name : names) out.add_joint_names(name);
  out.set_num_vertices(static_cast<int32_t>(n));
  if (format.weights == v1::WEIGHTS_FORMAT_DENSE) {
    out.mutable_dense()->Reserve(static_cast<int>(n * k));
    for (int64_t i = 0; i < n; ++i) {
      for (int64_t j = 0; j < k; ++j) out.add_dense(W(i, j));
    }
    return;
  }
  out.set_top_k(format.top_k);
  std::vector<int> order(static_cast<size_t>(k));
  for (int64_t i = 0; i < n; ++i) {
    std::iota(order.begin(), order.end(), 0);
    std::partial_sort(order.begin(), order.begin() + format.top_k, order.end(),
                      [&](int a, int b) { return W(i, a) > W(i, b); });
    float sum = 0;
    for (int t = 0; t < format.top_k; ++t) sum += W(i, order[t]);
    for (int t = 0; t < format.top_k; ++t) {
      out.add_joints(static_cast<uint32_t>(order[t]));
      out.add_weights(sum > 0 ? W(i, order[t]) / sum : 1.0f / format.top_k);
    }
  }
}

void FillKeypoints(const pipeline::Keypoints& K, const pipeline::PoseTransferRunner& runner,
                   v1::Keypoints& out) {
  for (const std::string& name : runner.joint_names()) out.add_joint_names(name);
  for (int parent : runner.joint_parents()) out.add_parents(parent);
  for (int64_t j = 0; j < K.rows(); ++j) {
    for (int c = 0; c < 3; ++c) out.add_positions(static_cast<float>(K(j, c)));
  }
}

void FillRotations(const pipeline::RunnerResult& r, const std::vector<std::string>& names,
                   v1::JointRotations& out) {
  for (const std::string& name : names) out.add_joint_names(name);
  for (size_t j = 0; j < r.local_rotations.size(); ++j) {
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) {
        out.add_local(static_cast<float>(r.local_rotations[j](a, b)));
        out.add_global(static_cast<float>(r.global_rotations[j](a, b)));
      }
    }
  }
}

void FillFacing(const pipeline::FacingReport& facing, v1::Facing& out) {
  switch (facing.origin) {
    case pipeline::FacingReport::Origin::kGiven: out.set_origin(v1::Facing::ORIGIN_GIVEN); break;
    case pipeline::FacingReport::Origin::kFromKeypoints:
      out.set_origin(v1::Facing::ORIGIN_RIG);
      break;
    case pipeline::FacingReport::Origin::kEstimated:
      out.set_origin(v1::Facing::ORIGIN_ESTIMATED);
      break;
  }
  for (int c = 0; c < 3; ++c) out.add_forward(static_cast<float>(facing.forward(c)));
  out.set_probability(static_cast<float>(facing.probability));
  out.set_opposite_probability(static_cast<float>(facing.opposite));
}

void FillModel(const ServableHandle& h, v1::ModelVersionId& out) {
  out.set_name(h.name);
  out.set_version(h.version);
}

absl::StatusOr<ServableHandle> GetModel(const ModelManager& models, const v1::ModelSpec& spec) {
  absl::StatusOr<ServableHandle> h = models.Get(spec.name(), spec.version());
  if (!h.ok()) return WithField(h.status(), "model");
  return h;
}

// The model version serving a request and the output format it asked for.
struct Serving {
  ServableHandle model;
  OutputFormat format;
};

absl::StatusOr<Serving> ResolveServing(const ModelManager& models, const v1::ModelSpec& spec,
                                       const v1::OutputOptions& output,
                                       const std::string& output_field) {
  Serving s;
  PT_ASSIGN_OR_RETURN(s.model, GetModel(models, spec));
  PT_ASSIGN_OR_RETURN(s.format,
                      CheckOutput(output, static_cast<int>(s.model.runner->joint_names().size()),
                                  output_field));
  return s;
}

// The deformed source as sequential Draco (keeps the vertex order) with the source's faces.
absl::StatusOr<std::string> EncodeResult(const pipeline::Mesh& source, const pipeline::Vertices& V,
                                         const OutputFormat& format) {
  pipeline::Mesh out;
  out.V = V;
  out.F = source.F;
  pipeline::DracoEncodeOptions options;
  options.method = pipeline::DracoMethod::kSequential;
  options.position_bits = format.position_bits;
  return pipeline::EncodeDraco(out, {}, options);
}

// The answer of one transfer (a TransferResponse or a TransferMotionFrame: they share
// these fields); the source's weights and keypoints only `with_source`.
template <typename Message>
absl::Status FillTransfer(const pipeline::Mesh& source, const pipeline::RunnerResult& r,
                          const Serving& serving, bool with_source, Message& out) {
  const std::vector<std::string>& names = serving.model.runner->joint_names();
  PT_ASSIGN_OR_RETURN(*out.mutable_deformed_draco(), EncodeResult(source, r.V, serving.format));
  if (with_source) {
    FillWeights(r.weights, names, serving.format, *out.mutable_weights());
    FillKeypoints(r.source_keypoints, *serving.model.runner, *out.mutable_source_keypoints());
  }
  FillKeypoints(r.target_keypoints, *serving.model.runner, *out.mutable_target_keypoints());
  FillKeypoints(r.result_keypoints, *serving.model.runner, *out.mutable_result_keypoints());
  FillRotations(r, names, *out.mutable_rotations());
  FillModel(serving.model, *out.mutable_model());
  return absl::OkStatus();
}

// Analyses one decoded mesh of a request. A source (reused across requests: a motion, a
// character retargeted many times) is looked up in and kept in the cache; a target is
// analysed without skinning weights and not cached.
absl::StatusOr<std::shared_ptr<const AnalysisResult>> AnalyzeMesh(
    const ServableHandle& model, const v1::Mesh& proto, const DecodedMesh& mesh,
    const std::string& field, AnalysisCache& cache, MetricsRegistry& metrics,
    AnalysisRole role, v1::Timings& timings) {
  const absl::Time start = absl::Now();
  const bool use_cache = role == AnalysisRole::kSource;
  std::string key;
  if (use_cache) {
    key = AnalysisCache::Key(model.name, model.version, proto.up_axis(), proto.forward_axis(),
                             proto.draco(), proto.has_rig() ? proto.rig().SerializeAsString() : "");
    if (std::shared_ptr<const AnalysisResult> hit = cache.Find(key)) {
      metrics.Increment("posetransfer_analysis_cache_total", {{"result", "hit"}});
      timings.set_source_cache_hit(true);
      return hit;
    }
    metrics.Increment("posetransfer_analysis_cache_total", {{"result", "miss"}});
  }
  DecodedRig rig;
  if (proto.has_rig()) {
    PT_ASSIGN_OR_RETURN(rig, DecodeRig(proto.rig(), model.runner->joint_names(),
                                       model.runner->tree(), mesh.mesh.num_vertices(),
                                       role == AnalysisRole::kSource, field + ".rig"));
  }
  absl::StatusOr<AnalysisResult> a =
      model.runner->Analyze(mesh.mesh, mesh.orientation, role,
                            rig.joints ? &*rig.joints : nullptr, rig.weights ? &*rig.weights : nullptr);
  if (!a.ok()) return WithField(a.status(), field);
  auto shared = std::make_shared<const AnalysisResult>(*std::move(a));
  if (use_cache) cache.Insert(key, shared);
  timings.set_analyze_ms(timings.analyze_ms() + MillisSince(start));
  return shared;
}

// The request's transfer options, checked against the model before any work is done.
absl::StatusOr<pipeline::TransferOptions> ReadTransferOptions(const v1::TransferOptions& proto,
                                                              const ServableHandle& model) {
  pipeline::TransferOptions options;
  options.keep_source_orientation = proto.keep_source_orientation();
  // The API's range (the runner also takes -1, which the API spells as unset).
  if (proto.has_fit_steps() && (proto.fit_steps() < 0 || proto.fit_steps() > 200)) {
    return WithField(absl::InvalidArgumentError(absl::StrCat(
                         "surface fit steps ", proto.fit_steps(),
                         ": give 0 (no fit) to 200, or leave it unset for the server's default")),
                     "options.fit_steps");
  }
  options.fit_steps = proto.has_fit_steps() ? proto.fit_steps() : -1;
  if (absl::Status s = pipeline::ValidateTransferOptions(options, model.runner->tree());
      !s.ok()) {
    return WithField(s, "options.fit_steps");
  }
  return options;
}

}  // namespace

absl::Status RequestHandler::Transfer(const v1::TransferRequest& request,
                                      v1::TransferResponse& response,
                                      const CallControl& call) const {
  const absl::Time start = absl::Now();
  v1::Timings& timings = *response.mutable_timings();
  PT_ASSIGN_OR_RETURN(const Serving serving, ResolveServing(models_, request.model(),
                                                             request.options().output(),
                                                             "options.output"));
  const ServableHandle& model = serving.model;
  PT_ASSIGN_OR_RETURN(const pipeline::TransferOptions options,
                      ReadTransferOptions(request.options(), model));
  PT_ASSIGN_OR_RETURN(const DecodedMesh source, DecodeMesh(request.source(), "source", limits_));
  PT_ASSIGN_OR_RETURN(const DecodedMesh target, DecodeMesh(request.target(), "target", limits_));
  timings.set_decode_ms(MillisSince(start));
  PT_RETURN_IF_ERROR(call.check());
  PT_ASSIGN_OR_RETURN(const auto s, AnalyzeMesh(model, request.source(), source, "source", cache_,
                                                metrics_, AnalysisRole::kSource, timings));
  PT_RETURN_IF_ERROR(call.check());
  PT_ASSIGN_OR_RETURN(const auto t, AnalyzeMesh(model, request.target(), target, "target", cache_,
                                                metrics_, AnalysisRole::kTarget, timings));
  PT_RETURN_IF_ERROR(call.check());
  const absl::Time transfer_start = absl::Now();
  PT_ASSIGN_OR_RETURN(const pipeline::RunnerResult r,
                      model.runner->Transfer(*s->analysis, *t->analysis, options));
  timings.set_transfer_ms(MillisSince(transfer_start));
  const absl::Time encode_start = absl::Now();
  PT_RETURN_IF_ERROR(FillTransfer(source.mesh, r, serving, /*with_source=*/true, response));
  FillFacing(s->facing, *response.mutable_source_facing());
  FillFacing(r.target_facing, *response.mutable_target_facing());
  timings.set_encode_ms(MillisSince(encode_start));
  timings.set_total_ms(MillisSince(start));
  return absl::OkStatus();
}

absl::Status RequestHandler::TransferMotion(
    const v1::TransferMotionRequest& request, const CallControl& call,
    const std::function<bool(v1::TransferMotionFrame&)>& emit) const {
  if (request.targets_size() == 0) {
    return WithField(absl::InvalidArgumentError("a motion needs at least one target"), "targets");
  }
  if (request.targets_size() > limits_.max_targets_per_motion) {
    return WithField(absl::ResourceExhaustedError(absl::StrCat(
                         request.targets_size(), " targets; this server takes at most ",
                         limits_.max_targets_per_motion, " per call: split the motion")),
                     "targets");
  }
  PT_ASSIGN_OR_RETURN(const Serving serving, ResolveServing(models_, request.model(),
                                                             request.options().output(),
                                                             "options.output"));
  const ServableHandle& model = serving.model;
  PT_ASSIGN_OR_RETURN(const pipeline::TransferOptions options,
                      ReadTransferOptions(request.options(), model));
  absl::Time start = absl::Now();
  PT_ASSIGN_OR_RETURN(const DecodedMesh source, DecodeMesh(request.source(), "source", limits_));
  v1::Timings source_timings;
  source_timings.set_decode_ms(MillisSince(start));
  PT_ASSIGN_OR_RETURN(const auto s, AnalyzeMesh(model, request.source(), source, "source", cache_,
                                                metrics_, AnalysisRole::kSource, source_timings));
  for (int i = 0; i < request.targets_size(); ++i) {
    PT_RETURN_IF_ERROR(call.check());
    v1::TransferMotionFrame frame;
    v1::Timings& timings = *frame.mutable_timings();
    if (i == 0) timings = source_timings;
    const absl::Time frame_start = absl::Now();
    const std::string field = absl::StrCat("targets[", i, "]");
    PT_ASSIGN_OR_RETURN(const DecodedMesh target, DecodeMesh(request.targets(i), field, limits_));
    timings.set_decode_ms(timings.decode_ms() + MillisSince(frame_start));
    PT_ASSIGN_OR_RETURN(const auto t, AnalyzeMesh(model, request.targets(i), target, field, cache_,
                                                  metrics_, AnalysisRole::kTarget, timings));
    const absl::Time transfer_start = absl::Now();
    PT_ASSIGN_OR_RETURN(const pipeline::RunnerResult r,
                        model.runner->Transfer(*s->analysis, *t->analysis, options));
    timings.set_transfer_ms(MillisSince(transfer_start));
    const absl::Time encode_start = absl::Now();
    frame.set_index(i);
    PT_RETURN_IF_ERROR(FillTransfer(source.mesh, r, serving, /*with_source=*/i == 0, frame));
    if (i == 0) FillFacing(s->facing, *frame.mutable_source_facing());
    FillFacing(r.target_facing, *frame.mutable_target_facing());
    timings.set_encode_ms(MillisSince(encode_start));
    timings.set_total_ms(MillisSince(i == 0 ? start : frame_start));
    if (!emit(frame)) return absl::CancelledError("the client stopped reading the motion");
  }
  return absl::OkStatus();
}

absl::Status RequestHandler::Analyze(const v1::AnalyzeRequest& request,
                                     v1::AnalyzeResponse& response,
                                     const CallControl& call) const {
  const absl::Time start = absl::Now();
  v1::Timings& timings = *response.mutable_timings();
  PT_ASSIGN_OR_RETURN(const Serving serving,
                      ResolveServing(models_, request.model(), request.output(), "output"));
  const ServableHandle& model = serving.model;
  const OutputFormat& format = serving.format;
  const std::vector<std::string>& names = model.runner->joint_names();
  PT_ASSIGN_OR_RETURN(const DecodedMesh mesh, DecodeMesh(request.mesh(), "mesh", limits_));
  timings.set_decode_ms(MillisSince(start));
  PT_RETURN_IF_ERROR(call.check());
  PT_ASSIGN_OR_RETURN(const auto a, AnalyzeMesh(model, request.mesh(), mesh, "mesh", cache_,
                                                metrics_, AnalysisRole::kSource, timings));
  FillKeypoints(a->keypoints, *model.runner, *response.mutable_keypoints());
  FillWeights(a->weights, names, format, *response.mutable_weights());
  FillFacing(a->facing, *response.mutable_facing());
  FillModel(model, *response.mutable_model());
  timings.set_total_ms(MillisSince(start));
  return absl::OkStatus();
}

namespace {

void FillStatus(const ModelState& state, v1::ModelStatus& out) {
  out.set_name(state.name);
  for (const VersionState& v : state.versions) {
    v1::VersionStatus& s = *out.add_versions();
    s.set_version(v.version);
    switch (v.state) {
      case VersionState::State::kLoading: s.set_state(v1::VersionStatus::LOADING); break;
      case VersionState::State::kAvailable: s.set_state(v1::VersionStatus::AVAILABLE); break;
      case VersionState::State::kFailed: s.set_state(v1::VersionStatus::FAILED); break;
      case VersionState::State::kUnloaded: s.set_state(v1::VersionStatus::UNLOADED); break;
    }
    s.set_reason(v.reason);
    s.set_skeleton(v.tree);
    for (const std::string& j : v.joint_names) s.add_joint_names(j);
    s.set_metrics_json(v.metrics_json);
  }
}

}  // namespace

absl::Status RequestHandler::ListModels(v1::ListModelsResponse& response) const {
  for (const ModelState& state : models_.States()) FillStatus(state, *response.add_models());
  return absl::OkStatus();
}

absl::Status RequestHandler::GetModelStatus(const v1::GetModelStatusRequest& request,
                                            v1::ModelStatus& response) const {
  absl::StatusOr<ModelState> state = models_.StateOf(request.name());
  if (!state.ok()) return WithField(state.status(), "name");
  FillStatus(*state, response);
  return absl::OkStatus();
}

}  // namespace posetransfer::server
