#include "server/pose_transfer_server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>

#include "server/token_authenticator.h"
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>

#include "absl/strings/str_cat.h"
#include "absl/synchronization/mutex.h"
#include "absl/synchronization/notification.h"
#include "pipeline/common/cpu_count.h"
#include "server/analysis_cache.h"
#include "server/metrics_http.h"
#include "server/pose_transfer_service.h"
#include "server/work_queue.h"

namespace posetransfer::server {

absl::Status ServerOptions::Validate() const {
  if (address.empty()) return absl::InvalidArgumentError("address is empty");
  if (model_root.empty()) return absl::InvalidArgumentError("model_root is empty");
  if (max_message_bytes < 1024) return absl::InvalidArgumentError("max_message_bytes < 1024");
  if (limits.max_vertices < 3) return absl::InvalidArgumentError("max_vertices < 3");
  if (limits.max_targets_per_motion < 1) return absl::InvalidArgumentError("max_targets < 1");
  if (worker_threads < 1) return absl::InvalidArgumentError("worker_threads < 1");
  if (queue_depth < 0) return absl::InvalidArgumentError("queue_depth < 0");
  if (poll_interval <= absl::ZeroDuration()) return absl::InvalidArgumentError("poll_interval <= 0");
  return pipeline::ValidateRunnerOptions(
      {.keypoint_readings = keypoint_readings,
       .keypoint_subsets = keypoint_subsets,
       .joint_placement_rounds = joint_placement_rounds,
       .keypoint_crop_rounds = keypoint_crop_rounds,
       .fit_steps = fit_steps});
}

struct PoseTransferServer::Parts {
  ServerOptions options;
  MetricsRegistry metrics;
  std::unique_ptr<AnalysisCache> cache;
  std::unique_ptr<WorkQueue> queue;
  std::unique_ptr<ModelManager> models;
  std::unique_ptr<RequestHandler> handler;
  std::unique_ptr<PoseTransferService> service;
  std::unique_ptr<grpc::Server> grpc_server;
  std::unique_ptr<MetricsHttpServer> metrics_http;
  int port = 0;
  absl::Mutex mu;
  bool serving_started ABSL_GUARDED_BY(mu) = false;
  bool shut_down ABSL_GUARDED_BY(mu) = false;
  absl::Notification stopped;
};

absl::StatusOr<std::unique_ptr<PoseTransferServer>> PoseTransferServer::Start(
    const ServerOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  std::shared_ptr<TokenAuthenticator> auth;
  if (!options.auth_tokens_file.empty()) {
    TokenAuthenticator::Options a;
    a.token_file = options.auth_tokens_file;
    if (options.public_health) a.public_methods.push_back("/grpc.health.v1.Health/");
    if (options.public_reflection) {
      a.public_methods.push_back("/grpc.reflection.v1alpha.ServerReflection/");
      a.public_methods.push_back("/grpc.reflection.v1.ServerReflection/");
    }
    absl::StatusOr<std::shared_ptr<TokenAuthenticator>> created = TokenAuthenticator::Create(std::move(a));
    if (!created.ok()) return created.status();
    auth = *std::move(created);
  }
  absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> credentials =
      MakeServerCredentials(options.security, options.address, auth);
  if (!credentials.ok()) return credentials.status();
  auto parts = std::make_unique<Parts>();
  Parts& p = *parts;
  p.options = options;
  DescribeServerMetrics(p.metrics);
  p.cache = std::make_unique<AnalysisCache>(options.analysis_cache_entries);
  p.queue = std::make_unique<WorkQueue>(options.worker_threads, options.queue_depth);

  std::unique_ptr<PoseTransferServer> server(new PoseTransferServer(std::move(parts)));
  pipeline::RunnerOptions runner;
  runner.threads = options.torch_threads > 0
                       ? options.torch_threads
                       : std::max(1, pipeline::UsableCpuCount() / options.worker_threads);
  runner.limits.max_vertices = options.limits.max_vertices;
  runner.mirror_keypoints = options.mirror_keypoints;
  runner.keypoint_readings = options.keypoint_readings;
  runner.keypoint_subsets = options.keypoint_subsets;
  runner.joint_placement_rounds = options.joint_placement_rounds;
  runner.keypoint_crop_rounds = options.keypoint_crop_rounds;
  runner.facing_vote_check = options.facing_vote_check;
  runner.facing_overlay_check = options.facing_overlay_check;
  runner.skeleton_twist = options.skeleton_twist;
  runner.bone_side_check = options.bone_side_check;
  runner.fit_steps = options.fit_steps;
  ModelManagerOptions m;
  m.root = options.model_root;
  m.policy = options.policy;
  m.poll_interval = options.poll_interval;
  m.default_model = options.default_model;
  m.loader = options.loader ? options.loader : DefaultModelLoader(runner);
  m.metrics = &p.metrics;
  PoseTransferServer* self = server.get();
  m.on_change = [self] { self->UpdateHealth(); };
  absl::StatusOr<std::unique_ptr<ModelManager>> models = ModelManager::Create(std::move(m));
  if (!models.ok()) return models.status();
  p.models = *std::move(models);
  p.handler = std::make_unique<RequestHandler>(*p.models, *p.cache, p.metrics, options.limits);
  p.service = std::make_unique<PoseTransferService>(*p.handler, *p.queue, p.metrics,
                                                    options.log_requests);

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  builder.AddListeningPort(options.address, *credentials, &p.port);
  builder.RegisterService(p.service.get());
  builder.SetMaxReceiveMessageSize(options.max_message_bytes);
  builder.SetMaxSendMessageSize(options.max_message_bytes);
  // gRPC shares ports by default (SO_REUSEPORT): a second server on a taken port would
  // silently split the traffic. Fail instead.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  p.grpc_server = builder.BuildAndStart();
  if (!p.grpc_server || p.port == 0) {
    return absl::UnavailableError(absl::StrCat("cannot listen on ", options.address));
  }
  if (!options.metrics_address.empty()) {
    absl::StatusOr<std::unique_ptr<MetricsHttpServer>> http =
        MetricsHttpServer::Start(options.metrics_address, p.metrics);
    if (!http.ok()) return http.status();
    p.metrics_http = *std::move(http);
  }
  {
    absl::MutexLock lock(&p.mu);
    p.serving_started = true;
  }
  server->UpdateHealth();
  return server;
}

PoseTransferServer::PoseTransferServer(std::unique_ptr<Parts> parts) : parts_(std::move(parts)) {}

PoseTransferServer::~PoseTransferServer() {
  Shutdown(absl::ZeroDuration());
  // Workers use the handler, and the manager's thread calls UpdateHealth: both stop
  // before the rest goes. UpdateHealth must not reach the manager while it is destroyed.
  {
    absl::MutexLock lock(&parts_->mu);
    parts_->serving_started = false;
  }
  parts_->queue.reset();
  parts_->models.reset();
}

int PoseTransferServer::port() const { return parts_->port; }
int PoseTransferServer::metrics_port() const {
  return parts_->metrics_http ? parts_->metrics_http->port() : 0;
}
ModelManager& PoseTransferServer::models() { return *parts_->models; }
MetricsRegistry& PoseTransferServer::metrics() { return parts_->metrics; }

void PoseTransferServer::UpdateHealth() {
  Parts& p = *parts_;
  absl::MutexLock lock(&p.mu);
  if (!p.serving_started || !p.grpc_server) return;
  grpc::HealthCheckServiceInterface* health = p.grpc_server->GetHealthCheckService();
  if (!health) return;
  bool any = false;
  for (const ModelState& model : p.models->States()) {
    bool serving = false;
    for (const VersionState& v : model.versions) {
      serving |= v.state == VersionState::State::kAvailable;
    }
    any |= serving;
    health->SetServingStatus(model.name, serving && !p.shut_down);
  }
  const bool overall = any && !p.shut_down;
  health->SetServingStatus("", overall);
  health->SetServingStatus("posetransfer.v1.PoseTransfer", overall);
}

bool PoseTransferServer::Shutdown(absl::Duration drain) {
  Parts& p = *parts_;
  {
    absl::MutexLock lock(&p.mu);
    if (p.shut_down) return true;
    p.shut_down = true;
  }
  if (!p.grpc_server) {  // Start failed before serving
    p.stopped.Notify();
    return true;
  }
  UpdateHealth();
  p.service->StartDraining();
  const absl::Time deadline = absl::Now() + drain;
  const bool drained = p.service->WaitForCalls(deadline);
  // Calls still running past the deadline are cancelled by gRPC.
  p.grpc_server->Shutdown(std::chrono::system_clock::now());
  p.grpc_server->Wait();
  p.metrics_http.reset();
  p.stopped.Notify();
  return drained;
}

void PoseTransferServer::Wait() { parts_->stopped.WaitForNotification(); }

}  // namespace posetransfer::server
