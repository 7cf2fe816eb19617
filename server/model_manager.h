// The manager of hot reload (TF Serving's AspiredVersionsManager): a background thread
// scans the repository (RootWatcher + poll interval), asks the pure policy what to do,
// loads one version at a time through the loader (which warms up and checks outputs),
// swaps it in atomically, and hands out shared handles: a request keeps the version it
// started with even when that version is unloaded meanwhile, and the memory of an
// unloaded version is freed when its last handle goes.
#ifndef POSETRANSFER_SERVER_MODEL_MANAGER_H_
#define POSETRANSFER_SERVER_MODEL_MANAGER_H_

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "pipeline/inference/pose_transfer_runner.h"
#include "server/metrics.h"
#include "server/model_source.h"
#include "server/version_policy.h"

namespace posetransfer::server {

/// Turns a version directory into a ready runner (load, warm up, check finite outputs).
using ModelLoader = std::function<absl::StatusOr<std::shared_ptr<const pipeline::PoseTransferRunner>>(
    const std::string& directory)>;

/// The production loader: PoseTransferRunner::Load, then one warm-up transfer of a small
/// built-in mesh whose outputs must be finite.
ModelLoader DefaultModelLoader(const pipeline::RunnerOptions& options);

struct ModelManagerOptions {
  std::string root;
  VersionPolicy policy;
  /// Rescan at least this often (inotify usually wakes the manager sooner).
  absl::Duration poll_interval = absl::Seconds(2);
  /// Model served for an empty name; "" = the only model when there is exactly one.
  std::string default_model;
  ModelLoader loader;
  /// Called (on the manager thread) after every change of any version's state.
  std::function<void()> on_change;
  /// Optional; gets posetransfer_loaded_versions and posetransfer_model_reloads_total.
  MetricsRegistry* metrics = nullptr;
};

struct ServableHandle {
  std::string name;
  int64_t version = 0;
  std::shared_ptr<const pipeline::PoseTransferRunner> runner;
};

struct VersionState {
  enum class State { kLoading, kAvailable, kFailed, kUnloaded };
  int64_t version = 0;
  State state = State::kLoading;
  std::string reason;  // why it failed
  std::string tree;
  std::vector<std::string> joint_names;
  std::string metrics_json;
};

struct ModelState {
  std::string name;
  std::vector<VersionState> versions;  // ascending
};

class ModelManager {
 public:
  /// Starts the manager thread; versions load in the background (WaitForIdle waits).
  /// InvalidArgument without a loader.
  static absl::StatusOr<std::unique_ptr<ModelManager>> Create(ModelManagerOptions options);
  /// Stops the manager thread; handles already given out stay valid.
  ~ModelManager();
  ModelManager(const ModelManager&) = delete;
  ModelManager& operator=(const ModelManager&) = delete;

  /// A serving version of `name` ("" = the default model): `version` 0 = the newest
  /// loaded one. NotFound for an unknown model or a version that does not exist or is
  /// not served; Unavailable while the model has nothing loaded yet.
  absl::StatusOr<ServableHandle> Get(const std::string& name, int64_t version) const;

  /// Every model seen on disk or loaded, by name.
  std::vector<ModelState> States() const;
  /// NotFound for an unknown model.
  absl::StatusOr<ModelState> StateOf(const std::string& name) const;

  /// Rescans now instead of at the next event or poll.
  void Poke();
  /// Blocks until a full scan found nothing left to do (or `timeout`); false on timeout.
  bool WaitForIdle(absl::Duration timeout);

 private:
  explicit ModelManager(ModelManagerOptions options);
  void Run();
  // One scan and at most one action; true when something changed.
  bool Step();
  std::string ResolveNameLocked(const std::string& name) const ABSL_SHARED_LOCKS_REQUIRED(mu_);
  void PublishMetricsLocked() ABSL_SHARED_LOCKS_REQUIRED(mu_);

  struct Model {
    std::map<int64_t, VersionState> versions;
    std::map<int64_t, ServableHandle> loaded;
    std::map<int64_t, std::string> failed_fingerprint;  // version -> manifest when it failed
  };

  const ModelManagerOptions options_;
  std::unique_ptr<RootWatcher> watcher_;
  mutable absl::Mutex mu_;
  std::map<std::string, Model> models_ ABSL_GUARDED_BY(mu_);
  // WaitForIdle asks for a generation; Run records the last one after which a full scan
  // found nothing to do.
  uint64_t poke_generation_ ABSL_GUARDED_BY(mu_) = 0;
  uint64_t idle_generation_ ABSL_GUARDED_BY(mu_) = 0;
  bool stop_ ABSL_GUARDED_BY(mu_) = false;
  std::thread thread_;
};

}  // namespace posetransfer::server

#endif  // POSETRANSFER_SERVER_MODEL_MANAGER_H_
