#include "pipeline/common/cpu_count.h"

#include <sched.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_split.h"

namespace posetransfer::pipeline {
namespace {

std::optional<int> CpusFromQuota(double quota, double period) {
  if (!(quota > 0) || !(period > 0)) return std::nullopt;
  return std::max(1, static_cast<int>(std::ceil(quota / period)));
}

// First line of a file, trimmed; empty when unreadable.
std::string ReadLine(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return std::string(absl::StripAsciiWhitespace(line));
}

std::optional<int> Min(std::optional<int> a, std::optional<int> b) {
  if (!a) return b;
  if (!b) return a;
  return std::min(*a, *b);
}

// The smallest quota of the cgroup at `path` (as /proc/self/cgroup names it) and of every
// cgroup above it; `quota_at` reads one cgroup's quota from its path.
template <typename QuotaAt>
std::optional<int> SmallestQuotaUpward(std::string path, QuotaAt quota_at) {
  std::optional<int> cpus;
  while (true) {
    cpus = Min(cpus, quota_at(path));
    if (path.empty() || path == "/") return cpus;
    path = path.substr(0, path.rfind('/'));
  }
}

// cgroup v2 keeps `cpu.max` in /sys/fs/cgroup/PATH; v1's cpu controller is mounted at
// /sys/fs/cgroup/cpu (inside a container its root is the container's own cgroup, so the
// walk up reaches the container's quota even where PATH names the host's hierarchy).
std::optional<int> CgroupV2Quota(const std::string& path) {
  return CpusFromCpuMax(ReadLine("/sys/fs/cgroup" + path + "/cpu.max"));
}
std::optional<int> CgroupV1Quota(const std::string& path) {
  const std::string dir = "/sys/fs/cgroup/cpu" + path;
  return CpusFromCfsQuota(ReadLine(dir + "/cpu.cfs_quota_us"), ReadLine(dir + "/cpu.cfs_period_us"));
}

}  // namespace

std::optional<int> CpusFromCpuMax(absl::string_view cpu_max) {
  const std::vector<absl::string_view> parts =
      absl::StrSplit(absl::StripAsciiWhitespace(cpu_max), ' ', absl::SkipEmpty());
  double quota = 0, period = 0;
  if (parts.size() != 2 || !absl::SimpleAtod(parts[0], &quota) ||
      !absl::SimpleAtod(parts[1], &period)) {
    return std::nullopt;  // "max 100000" (unlimited) lands here too
  }
  return CpusFromQuota(quota, period);
}

std::optional<int> CpusFromCfsQuota(absl::string_view quota_us, absl::string_view period_us) {
  double quota = 0, period = 0;
  if (!absl::SimpleAtod(absl::StripAsciiWhitespace(quota_us), &quota) ||
      !absl::SimpleAtod(absl::StripAsciiWhitespace(period_us), &period)) {
    return std::nullopt;
  }
  return CpusFromQuota(quota, period);
}

int UsableCpuCount() {
  int cpus = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  cpu_set_t mask;
  if (sched_getaffinity(0, sizeof(mask), &mask) == 0) cpus = std::max(1, CPU_COUNT(&mask));
  // /proc/self/cgroup lines: "0::/path" (v2) or "ID:cpu,cpuacct:/path" (v1).
  std::ifstream in("/proc/self/cgroup");
  std::string line;
  std::optional<int> quota;
  while (std::getline(in, line)) {
    const std::vector<std::string> f = absl::StrSplit(line, absl::MaxSplits(':', 2));
    if (f.size() != 3) continue;
    if (f[0] == "0" && f[1].empty()) quota = Min(quota, SmallestQuotaUpward(f[2], CgroupV2Quota));
    const std::vector<absl::string_view> controllers = absl::StrSplit(f[1], ',');
    if (std::find(controllers.begin(), controllers.end(), "cpu") != controllers.end()) {
      quota = Min(quota, SmallestQuotaUpward(f[2], CgroupV1Quota));
    }
  }
  return quota ? std::min(cpus, *quota) : cpus;
}

}  // namespace posetransfer::pipeline
