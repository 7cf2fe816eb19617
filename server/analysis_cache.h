// A bounded LRU cache of source analyses keyed by mesh content and model version, so
// repeated sources (motions, the same character many times) skip the keypoint and
// skinning networks. Thread-safe.
#ifndef POSETRANSFER_SERVER_ANALYSIS_CACHE_H_
#define POSETRANSFER_SERVER_ANALYSIS_CACHE_H_

#include <cstdint>
#include <list>
#include <memory>
#include <string>
#include <unordered_map>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"
#include "pipeline/inference/pose_transfer_runner.h"

namespace posetransfer::server {

class AnalysisCache {
 public:
  /// Keeps at most `capacity` analyses (0 disables the cache).
  explicit AnalysisCache(size_t capacity) : capacity_(capacity) {}

  /// Key of an analysis: the model version, the up and forward axes (wire values), the
  /// sha256 of the Draco bytes and, when a rig came with the mesh, that of its serialised
  /// v1::Rig (the same mesh with another rig is another analysis).
  static std::string Key(const std::string& model, int64_t version, int up_axis, int forward_axis,
                         const std::string& draco_bytes, const std::string& rig_bytes = "");

  /// The cached analysis (and marks it most recently used), or nullptr.
  std::shared_ptr<const pipeline::AnalysisResult> Find(const std::string& key);
  /// Stores `analysis`, evicting the least recently used entry when full.
  void Insert(const std::string& key, std::shared_ptr<const pipeline::AnalysisResult> analysis);
  size_t size() const;

 private:
  using Entry = std::pair<std::string, std::shared_ptr<const pipeline::AnalysisResult>>;
  const size_t capacity_;
  mutable absl::Mutex mu_;
  std::list<Entry> order_ ABSL_GUARDED_BY(mu_);  // most recent first
  std::unordered_map<std::string, std::list<Entry>::iterator> index_ ABSL_GUARDED_BY(mu_);
};

}  // namespace posetransfer::server

#endif  // POSETRANSFER_SERVER_ANALYSIS_CACHE_H_
