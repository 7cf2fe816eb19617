// posetransfer-server assembled: model manager (hot reload), analysis cache, work
// queue, the PoseTransfer service, grpc.health.v1 (overall and per model), server
// reflection and the /metrics endpoint.
#ifndef POSETRANSFER_SERVER_POSE_TRANSFER_SERVER_H_
#define POSETRANSFER_SERVER_POSE_TRANSFER_SERVER_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "server/metrics.h"
#include "server/model_manager.h"
#include "server/request_handler.h"
#include "server/transport_security.h"

namespace posetransfer::server {

struct ServerOptions {
  /// gRPC listening address; port 0 picks a free port (see PoseTransferServer::port()).
  std::string address = "127.0.0.1:50051";
  std::string model_root = "models";
  VersionPolicy policy;
  absl::Duration poll_interval = absl::Seconds(2);
  std::string default_model;
  /// Largest request or response message.
  int max_message_bytes = 64 << 20;
  RequestLimits limits;
  /// Workers running transfers, and how many admitted calls may wait for one.
  int worker_threads = 2;
  int queue_depth = 16;
  /// LibTorch intra-op threads per transfer (0 = UsableCpuCount() / workers: the CPUs the
  /// affinity mask and cgroup quota allow, not the host's).
  int torch_threads = 0;
  /// pipeline::RunnerOptions::mirror_keypoints for every model.
  bool mirror_keypoints = false;
  /// pipeline::RunnerOptions::keypoint_readings for every model.
  int keypoint_readings = 1;
  /// pipeline::RunnerOptions::keypoint_subsets for every model (-1: each model's default).
  int keypoint_subsets = -1;
  /// pipeline::RunnerOptions::joint_placement_rounds for every model (-1: the default).
  int joint_placement_rounds = -1;
  /// pipeline::RunnerOptions::keypoint_crop_rounds for every model (-1: the default).
  int keypoint_crop_rounds = -1;
  /// pipeline::RunnerOptions::facing_vote_check for every model.
  bool facing_vote_check = true;
  /// pipeline::RunnerOptions::facing_overlay_check for every model.
  bool facing_overlay_check = true;
  /// pipeline::RunnerOptions::skeleton_twist for every model.
  bool skeleton_twist = true;
  /// pipeline::RunnerOptions::bone_side_check for every model.
  bool bone_side_check = true;
  /// pipeline::RunnerOptions::fit_steps for every model: the surface fit's steps for
  /// requests that leave options.fit_steps unset (-1: the default).
  int fit_steps = -1;
  /// Source analyses kept (0 disables the cache).
  size_t analysis_cache_entries = 64;
  /// "host:port" of /metrics, or "" for none.
  std::string metrics_address;
  bool log_requests = true;
  /// TLS / mutual TLS, or plaintext (loopback only unless allow_insecure).
  TransportSecurityOptions security;
  /// Bearer tokens every call must carry (token_authenticator.h); "" accepts any caller.
  std::string auth_tokens_file;
  /// With tokens: whether grpc.health.v1 and server reflection answer without one.
  bool public_health = true;
  bool public_reflection = false;
  /// Replaces the production loader (tests).
  ModelLoader loader;

  /// InvalidArgument naming the first bad field.
  absl::Status Validate() const;
};

class PoseTransferServer {
 public:
  /// Binds, starts serving and starts loading models in the background (health is
  /// NOT_SERVING until a model is available). Unavailable when the address is taken;
  /// InvalidArgument / NotFound for bad security settings (transport_security.h).
  static absl::StatusOr<std::unique_ptr<PoseTransferServer>> Start(const ServerOptions& options);
  /// Shutdown(zero) when not called before.
  ~PoseTransferServer();

  int port() const;
  int metrics_port() const;
  ModelManager& models();
  MetricsRegistry& metrics();

  /// Health NOT_SERVING, new calls UNAVAILABLE, then waits up to `drain` for admitted
  /// calls to finish before stopping gRPC (calls still running then are cancelled).
  /// Returns false if the drain timed out. Idempotent.
  bool Shutdown(absl::Duration drain);

  /// Blocks until Shutdown has stopped the server.
  void Wait();

 private:
  struct Parts;
  explicit PoseTransferServer(std::unique_ptr<Parts> parts);
  void UpdateHealth();
  std::unique_ptr<Parts> parts_;
};

}  // namespace posetransfer::server

#endif  // POSETRANSFER_SERVER_POSE_TRANSFER_SERVER_H_
