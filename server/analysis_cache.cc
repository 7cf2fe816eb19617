#include "server/analysis_cache.h"

#include "absl/strings/str_cat.h"
#include "pipeline/common/sha256.h"

namespace posetransfer::server {

std::string AnalysisCache::Key(const std::string& model, int64_t version, int up_axis,
                               int forward_axis, const std::string& draco_bytes,
                               const std::string& rig_bytes) {
  std::string key = absl::StrCat(model, "/", version, "/", up_axis, "/", forward_axis, "/",
                                 pipeline::Sha256Hex(draco_bytes));
  if (!rig_bytes.empty()) absl::StrAppend(&key, "/rig/", pipeline::Sha256Hex(rig_bytes));
  return key;
}

std::shared_ptr<const pipeline::AnalysisResult> AnalysisCache::Find(const std::string& key) {
  absl::MutexLock lock(&mu_);
  const auto it = index_.find(key);
  if (it == index_.end()) return nullptr;
  order_.splice(order_.begin(), order_, it->second);
  return it->second->second;
}

void AnalysisCache::Insert(const std::string& key,
                           std::shared_ptr<const pipeline::AnalysisResult> analysis) {
  if (capacity_ == 0) return;
  absl::MutexLock lock(&mu_);
  const auto it = index_.find(key);
  if (it != index_.end()) {
    it->second->second = std::move(analysis);
    order_.splice(order_.begin(), order_, it->second);
    return;
  }
  order_.emplace_front(key, std::move(analysis));
  index_[key] = order_.begin();
  while (order_.size() > capacity_) {
    index_.erase(order_.back().first);
    order_.pop_back();
  }
}

size_t AnalysisCache::size() const {
  absl::MutexLock lock(&mu_);
  return order_.size();
}

}  // namespace posetransfer::server
