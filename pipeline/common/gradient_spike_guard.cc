#include "pipeline/common/gradient_spike_guard.h"

#include <algorithm>
#include <cmath>

namespace posetransfer::pipeline {

GradientSpikeGuard::GradientSpikeGuard(double factor, size_t window, size_t min_history)
    : factor_(factor), window_(std::max<size_t>(window, 1)), min_history_(min_history) {}

bool GradientSpikeGuard::Accept(double norm) {
  if (factor_ <= 0) return true;
  if (!std::isfinite(norm)) return false;  // not recorded: it would poison the median
  bool accept = true;
  last_median_ = 0;
  if (norms_.size() >= std::max<size_t>(min_history_, 1)) {
    std::vector<double> sorted(norms_.begin(), norms_.end());
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    last_median_ = sorted[sorted.size() / 2];
    accept = norm <= factor_ * last_median_;
  }
  norms_.push_back(norm);
  if (norms_.size() > window_) norms_.pop_front();
  return accept;
}

void GradientSpikeGuard::Restore(const std::vector<double>& history) {
  norms_.assign(history.begin(), history.end());
  while (norms_.size() > window_) norms_.pop_front();
}

}  // namespace posetransfer::pipeline
