#include "server/metrics.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_replace.h"

namespace posetransfer::server {
namespace {

std::string RenderLabels(const Labels& labels) {
  if (labels.empty()) return "";
  std::string out = "{";
  for (size_t i = 0; i < labels.size(); ++i) {
    const std::string value = absl::StrReplaceAll(
        labels[i].second, {{"\\", "\\\\"}, {"\"", "\\\""}, {"\n", "\\n"}});
    absl::StrAppend(&out, i ? "," : "", labels[i].first, "=\"", value, "\"");
  }
  return out + "}";
}

// `rendered` labels "{a="b"}" plus one more label.
std::string WithLabel(const std::string& rendered, const std::string& label) {
  if (rendered.empty()) return absl::StrCat("{", label, "}");
  return absl::StrCat(rendered.substr(0, rendered.size() - 1), ",", label, "}");
}

std::string Number(double v) {
  if (std::isinf(v)) return v > 0 ? "+Inf" : "-Inf";
  return absl::StrFormat("%.17g", v);
}

}  // namespace

void MetricsRegistry::Describe(const std::string& name, Type type, const std::string& help,
                               std::vector<double> buckets) {
  absl::MutexLock lock(&mu_);
  Family& f = families_[name];
  f.type = type;
  f.help = help;
  f.bounds = std::move(buckets);
}

MetricsRegistry::Family& MetricsRegistry::FamilyLocked(const std::string& name) {
  return families_[name];  // an undeclared name becomes an untyped counter family
}

void MetricsRegistry::Increment(const std::string& name, const Labels& labels, double delta) {
  absl::MutexLock lock(&mu_);
  FamilyLocked(name).series[RenderLabels(labels)].value += delta;
}

void MetricsRegistry::Set(const std::string& name, const Labels& labels, double value) {
  absl::MutexLock lock(&mu_);
  FamilyLocked(name).series[RenderLabels(labels)].value = value;
}

void MetricsRegistry::Observe(const std::string& name, const Labels& labels, double value) {
  absl::MutexLock lock(&mu_);
  Family& f = FamilyLocked(name);
  Series& s = f.series[RenderLabels(labels)];
  s.buckets.resize(f.bounds.size());
  for (size_t b = 0; b < f.bounds.size(); ++b) {
    if (value <= f.bounds[b]) ++s.buckets[b];
  }
  ++s.count;
  s.sum += value;
}

double MetricsRegistry::Value(const std::string& name, const Labels& labels) const {
  absl::MutexLock lock(&mu_);
  const auto f = families_.find(name);
  if (f == families_.end()) return 0;
  const auto s = f->second.series.find(RenderLabels(labels));
  return s == f->second.series.end() ? 0 : s->second.value;
}

std::string MetricsRegistry::Render() const {
  absl::MutexLock lock(&mu_);
  std::string out;
  for (const auto& [name, f] : families_) {
    const char* type = f.type == Type::kCounter ? "counter"
                       : f.type == Type::kGauge ? "gauge"
                                                : "histogram";
    absl::StrAppend(&out, "# HELP ", name, " ", f.help, "\n# TYPE ", name, " ", type, "\n");
    for (const auto& [labels, s] : f.series) {
      if (f.type != Type::kHistogram) {
        absl::StrAppend(&out, name, labels, " ", Number(s.value), "\n");
        continue;
      }
      for (size_t b = 0; b < f.bounds.size(); ++b) {
        absl::StrAppend(&out, name, "_bucket",
                        WithLabel(labels, absl::StrCat("le=\"", Number(f.bounds[b]), "\"")), " ",
                        b < s.buckets.size() ? s.buckets[b] : 0, "\n");
      }
      absl::StrAppend(&out, name, "_bucket", WithLabel(labels, "le=\"+Inf\""), " ", s.count, "\n",
                      name, "_sum", labels, " ", Number(s.sum), "\n", name, "_count", labels, " ",
                      s.count, "\n");
    }
  }
  return out;
}

void DescribeServerMetrics(MetricsRegistry& registry) {
  using Type = MetricsRegistry::Type;
  registry.Describe("posetransfer_requests_total", Type::kCounter,
                    "Finished RPCs by method and gRPC status code.");
  registry.Describe("posetransfer_request_seconds", Type::kHistogram,
                    "RPC latency in seconds by method.",
                    {0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10, 30});
  registry.Describe("posetransfer_in_flight_requests", Type::kGauge,
                    "RPCs accepted and not yet finished.");
  registry.Describe("posetransfer_loaded_versions", Type::kGauge,
                    "Model versions loaded and serving, by model.");
  registry.Describe("posetransfer_model_reloads_total", Type::kCounter,
                    "Model version loads by model and result (success or failure).");
  registry.Describe("posetransfer_analysis_cache_total", Type::kCounter,
                    "Source analysis cache lookups by result (hit or miss).");
}

}  // namespace posetransfer::server
