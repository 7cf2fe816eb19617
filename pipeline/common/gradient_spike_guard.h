// Skips optimizer updates whose gradient norm is far above the recent ones. With Adam, one
// batch whose gradient is many times the usual moves parameters far even after clipping
// (Adam divides by the running second moment, which the usual batches keep small);
// skipping that step costs one batch. It does not stop a run that drifts off over many
// ordinary-looking steps: that needs a lower learning rate.
#ifndef POSETRANSFER_PIPELINE_COMMON_GRADIENT_SPIKE_GUARD_H_
#define POSETRANSFER_PIPELINE_COMMON_GRADIENT_SPIKE_GUARD_H_

#include <cstddef>
#include <deque>
#include <vector>

namespace posetransfer::pipeline {

class GradientSpikeGuard {
 public:
  /// `factor` <= 0 turns the guard off (Accept is always true). The median is over the
  /// last `window` norms (skipped ones included, so a lasting rise in the gradients is
  /// accepted once it fills half the window); no step is skipped before `min_history`
  /// norms are known.
  explicit GradientSpikeGuard(double factor, size_t window = 100, size_t min_history = 20);

  /// Records `norm` (the gradient norm before clipping) and says whether to take the
  /// update: false when norm > factor x the median of the norms before it, or not finite.
  bool Accept(double norm);
  /// The median Accept compared the last norm with (0 before min_history norms).
  double last_median() const { return last_median_; }

  /// Forgets the history, e.g. where the loss changes (a new training phase).
  void Reset() { norms_.clear(); }
  /// The history, oldest first, for checkpoints; Restore puts it back.
  std::vector<double> History() const { return {norms_.begin(), norms_.end()}; }
  void Restore(const std::vector<double>& history);

 private:
  double factor_;
  size_t window_, min_history_;
  std::deque<double> norms_;
  double last_median_ = 0;
};

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_COMMON_GRADIENT_SPIKE_GUARD_H_
