// Prometheus metrics of the server (text exposition format 0.0.4): counters, gauges
// and histograms keyed by label sets. Thread-safe.
#ifndef POSETRANSFER_SERVER_METRICS_H_
#define POSETRANSFER_SERVER_METRICS_H_

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"

namespace posetransfer::server {

using Labels = std::vector<std::pair<std::string, std::string>>;

class MetricsRegistry {
 public:
  enum class Type { kCounter, kGauge, kHistogram };

  /// Declares a metric family (its # HELP / # TYPE lines). Histograms use `buckets`
  /// (upper bounds, ascending; +Inf is implied).
  void Describe(const std::string& name, Type type, const std::string& help,
                std::vector<double> buckets = {});

  void Increment(const std::string& name, const Labels& labels, double delta = 1);
  void Set(const std::string& name, const Labels& labels, double value);
  void Observe(const std::string& name, const Labels& labels, double value);

  /// The value of a counter or gauge (0 when never touched), for tests and logs.
  double Value(const std::string& name, const Labels& labels) const;

  /// All families in the text exposition format.
  std::string Render() const;

 private:
  struct Series {
    double value = 0;                 // counter / gauge
    std::vector<uint64_t> buckets;    // histogram: cumulative counts per bound
    uint64_t count = 0;
    double sum = 0;
  };
  struct Family {
    Type type = Type::kCounter;
    std::string help;
    std::vector<double> bounds;
    std::map<std::string, Series> series;  // by rendered label set
  };
  Family& FamilyLocked(const std::string& name) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);

  mutable absl::Mutex mu_;
  std::map<std::string, Family> families_ ABSL_GUARDED_BY(mu_);
};

/// The families the server records, declared on `registry`.
void DescribeServerMetrics(MetricsRegistry& registry);

}  // namespace posetransfer::server

#endif  // POSETRANSFER_SERVER_METRICS_H_
