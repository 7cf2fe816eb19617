// posetransfer-server: flags -> ServerOptions -> serve until SIGTERM/SIGINT, then drain.
#include <csignal>
#include <cstdio>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/flags/usage.h"
#include "absl/time/time.h"
#include "server/pose_transfer_server.h"

ABSL_FLAG(std::string, address, "127.0.0.1:50051", "gRPC listening address (host:port)");
ABSL_FLAG(std::string, model_root, "models", "model repository: ROOT/<name>/<version>/");
ABSL_FLAG(double, poll_interval, 2.0, "seconds between repository scans (inotify wakes sooner)");
ABSL_FLAG(std::string, version_policy, "latest", "latest, or pinned:N");
ABSL_FLAG(std::string, default_model, "", "model for requests without a name (default: the only one)");
ABSL_FLAG(int, max_message_bytes, 64 << 20, "largest request or response");
ABSL_FLAG(int64_t, max_vertices, 200000, "most vertices per mesh");
ABSL_FLAG(int, max_targets, 256, "most targets per TransferMotion call");
ABSL_FLAG(int, worker_threads, 2, "threads running transfers");
ABSL_FLAG(int, queue_depth, 16, "admitted calls that may wait for a worker");
ABSL_FLAG(int, torch_threads, 0,
          "LibTorch threads (0 = usable CPUs / workers; usable: the affinity mask and cgroup CPU quota)");
ABSL_FLAG(bool, mirror_keypoints, false,
          "the keypoint detector also reads each mesh's mirror image and averages both answers "
          "(more accurate keypoints, about 15 ms more per 7k-vertex mesh)");
ABSL_FLAG(int, keypoint_readings, 1,
          "sets of surface samples the keypoint detector reads of each mesh, its answers "
          "averaged (1 to 8; each set is one more detector pass per mesh)");
ABSL_FLAG(int, keypoint_subsets, -1,
          "interleaved subsets the keypoint detector reads each set of samples as, its answers "
          "averaged (1 to 4; -1 = each model's default: 2 for humanoid models, 1 for others)");
ABSL_FLAG(int, joint_placement_rounds, -1,
          "rounds of joint placement from skinning weights after detection (0 = none, up to 8, "
          "-1 = the default, 2; each round runs the skinning network on 1,024 points of each "
          "mesh)");
ABSL_FLAG(int, keypoint_crop_rounds, -1,
          "rounds of the crop refiner after joint placement, for models that have one (0 = "
          "none, up to 4, -1 = the default, 2; each corrects every keypoint from the mesh's "
          "dense surface samples nearest to it)");
ABSL_FLAG(bool, facing_vote_check, true,
          "turn an estimated facing round where the keypoint detector's votes are clearly "
          "sharper from behind and the facing network finds that plausible (extra detector "
          "passes for those meshes only)");
ABSL_FLAG(bool, facing_overlay_check, true,
          "where a target's estimated facing is ambiguous, also read it turned round and keep "
          "that reading if the source posed by it overlays the target closer (a second target "
          "analysis and two more poses, for those transfers only)");
ABSL_FLAG(bool, bone_side_check, true,
          "drop a source's skinning weights on bones that lie outside the surface around "
          "their vertex (posed sources whose parts touch)");
ABSL_FLAG(int, fit_steps, -1,
          "surface fit steps of humanoid models' transfers whose request leaves "
          "options.fit_steps unset (0 = none, up to 200, -1 = the default, 1; about 10 ms "
          "a step)");
ABSL_FLAG(bool, skeleton_twist, true,
          "take the twist of hips, shoulders and the chest from the skeleton where a bent knee "
          "or elbow, or the collars, show it (instead of from the twist network alone)");
ABSL_FLAG(int, cache_entries, 64, "source analyses kept for repeated sources (0 = off)");
ABSL_FLAG(std::string, metrics_address, "", "host:port for Prometheus /metrics ('' = off)");
ABSL_FLAG(double, drain_seconds, 10.0, "on SIGTERM, how long in-flight calls may finish");
ABSL_FLAG(bool, log_requests, true, "one log line per request on stderr");
ABSL_FLAG(std::string, tls_cert, "", "PEM certificate chain: serve TLS (with --tls_key)");
ABSL_FLAG(std::string, tls_key, "", "PEM private key of --tls_cert");
ABSL_FLAG(std::string, tls_client_ca, "", "PEM CAs: require client certificates from them (mTLS)");
ABSL_FLAG(bool, allow_insecure, false, "allow plaintext on a non-loopback address");
ABSL_FLAG(std::string, auth_tokens, "", "file of bearer tokens, one per line (reloaded on change)");
ABSL_FLAG(bool, public_health, true, "with --auth_tokens: health checks need no token");
ABSL_FLAG(bool, public_reflection, false, "with --auth_tokens: reflection needs no token");

namespace {

int Run() {
  using posetransfer::server::PoseTransferServer;
  using posetransfer::server::ServerOptions;
  ServerOptions o;
  o.address = absl::GetFlag(FLAGS_address);
  o.model_root = absl::GetFlag(FLAGS_model_root);
  o.poll_interval = absl::Seconds(absl::GetFlag(FLAGS_poll_interval));
  absl::StatusOr<posetransfer::server::VersionPolicy> policy =
      posetransfer::server::VersionPolicy::Parse(absl::GetFlag(FLAGS_version_policy));
  if (!policy.ok()) {
    std::fprintf(stderr, "posetransfer-server: %s\n", policy.status().ToString().c_str());
    return 2;
  }
  o.policy = *policy;
  o.default_model = absl::GetFlag(FLAGS_default_model);
  o.max_message_bytes = absl::GetFlag(FLAGS_max_message_bytes);
  o.limits.max_mesh_bytes = o.max_message_bytes;
  o.limits.max_vertices = absl::GetFlag(FLAGS_max_vertices);
  o.limits.max_targets_per_motion = absl::GetFlag(FLAGS_max_targets);
  o.worker_threads = absl::GetFlag(FLAGS_worker_threads);
  o.queue_depth = absl::GetFlag(FLAGS_queue_depth);
  o.torch_threads = absl::GetFlag(FLAGS_torch_threads);
  o.mirror_keypoints = absl::GetFlag(FLAGS_mirror_keypoints);
  o.keypoint_readings = absl::GetFlag(FLAGS_keypoint_readings);
  o.keypoint_subsets = absl::GetFlag(FLAGS_keypoint_subsets);
  o.joint_placement_rounds = absl::GetFlag(FLAGS_joint_placement_rounds);
  o.keypoint_crop_rounds = absl::GetFlag(FLAGS_keypoint_crop_rounds);
  o.facing_vote_check = absl::GetFlag(FLAGS_facing_vote_check);
  o.facing_overlay_check = absl::GetFlag(FLAGS_facing_overlay_check);
  o.skeleton_twist = absl::GetFlag(FLAGS_skeleton_twist);
  o.bone_side_check = absl::GetFlag(FLAGS_bone_side_check);
  o.fit_steps = absl::GetFlag(FLAGS_fit_steps);
  o.analysis_cache_entries = static_cast<size_t>(std::max(0, absl::GetFlag(FLAGS_cache_entries)));
  o.metrics_address = absl::GetFlag(FLAGS_metrics_address);
  o.log_requests = absl::GetFlag(FLAGS_log_requests);
  o.security.tls_cert_file = absl::GetFlag(FLAGS_tls_cert);
  o.security.tls_key_file = absl::GetFlag(FLAGS_tls_key);
  o.security.tls_client_ca_file = absl::GetFlag(FLAGS_tls_client_ca);
  o.security.allow_insecure = absl::GetFlag(FLAGS_allow_insecure);
  o.auth_tokens_file = absl::GetFlag(FLAGS_auth_tokens);
  o.public_health = absl::GetFlag(FLAGS_public_health);
  o.public_reflection = absl::GetFlag(FLAGS_public_reflection);

  // Signals go to the thread that waits for them, not to gRPC's or LibTorch's threads.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  absl::StatusOr<std::unique_ptr<PoseTransferServer>> server = PoseTransferServer::Start(o);
  if (!server.ok()) {
    std::fprintf(stderr, "posetransfer-server: %s\n", server.status().ToString().c_str());
    return 1;
  }
  std::fprintf(stderr, "posetransfer-server listening on port %d, models from %s%s\n",
               (*server)->port(), o.model_root.c_str(),
               o.metrics_address.empty()
                   ? ""
                   : (", metrics on port " + std::to_string((*server)->metrics_port())).c_str());
  int signal = 0;
  sigwait(&signals, &signal);
  const double drain = absl::GetFlag(FLAGS_drain_seconds);
  std::fprintf(stderr, "posetransfer-server: signal %d, draining for up to %.1f s\n", signal, drain);
  const bool drained = (*server)->Shutdown(absl::Seconds(drain));
  std::fprintf(stderr, "posetransfer-server: %s\n",
               drained ? "drained, exiting" : "drain timed out; remaining calls cancelled");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  absl::SetProgramUsageMessage(
      "posetransfer-server --address 127.0.0.1:50051 --model_root models [flags]");
  absl::ParseCommandLine(argc, argv);
  return Run();
}
