// What the model repository on disk offers (TF Serving's Source): the version folders
// ROOT/<name>/<version>/ and a watcher that wakes the manager when they change.
#ifndef POSETRANSFER_SERVER_MODEL_SOURCE_H_
#define POSETRANSFER_SERVER_MODEL_SOURCE_H_

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/time/time.h"

namespace posetransfer::server {

struct VersionOnDisk {
  int64_t version = 0;
  std::string directory;
  /// Size and modification time of manifest.json ("" while it is missing): a version
  /// that failed to load is retried once this changes.
  std::string fingerprint;
};

/// Model name -> its versions, ascending. Names are folders of `root` not starting
/// with '.'; versions are sub-folders named by a positive integer (temporary folders
/// such as .tmp-3-1234 are skipped). A missing root gives an empty map.
std::map<std::string, std::vector<VersionOnDisk>> ScanModelRoot(const std::string& root);

/// inotify on the root and every model folder (falls back to plain timeouts where
/// inotify is unavailable). IMPORTANT: one thread calls Wait; Wake may come from any.
class RootWatcher {
 public:
  static std::unique_ptr<RootWatcher> Create(const std::string& root);
  ~RootWatcher();
  RootWatcher(const RootWatcher&) = delete;
  RootWatcher& operator=(const RootWatcher&) = delete;

  /// Blocks until something under the root changes, Wake() is called, or `timeout`.
  void Wait(absl::Duration timeout);
  /// Makes the current or next Wait return at once.
  void Wake();

 private:
  explicit RootWatcher(std::string root);
  void AddWatches();
  std::string root_;
  int inotify_fd_ = -1;
  int wake_fd_ = -1;
  std::map<std::string, int> watches_;  // folder -> watch descriptor
};

}  // namespace posetransfer::server

#endif  // POSETRANSFER_SERVER_MODEL_SOURCE_H_
