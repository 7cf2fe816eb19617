// How many CPUs this process may use. std::thread::hardware_concurrency() counts every
// online CPU of the host, also inside a container limited to two of them (docker --cpus,
// a Kubernetes CPU limit) or a process pinned by taskset; thread pools sized from it then
// oversubscribe, and LibTorch's spinning OpenMP threads slow to a crawl.
#ifndef POSETRANSFER_PIPELINE_COMMON_CPU_COUNT_H_
#define POSETRANSFER_PIPELINE_COMMON_CPU_COUNT_H_

#include <optional>

#include "absl/strings/string_view.h"

namespace posetransfer::pipeline {

/// CPUs a cgroup v2 `cpu.max` value ("QUOTA PERIOD" or "max PERIOD", in microseconds)
/// grants, rounded up ("150000 100000" -> 2); nullopt when unlimited or malformed.
std::optional<int> CpusFromCpuMax(absl::string_view cpu_max);

/// The same for cgroup v1's cpu.cfs_quota_us and cpu.cfs_period_us (quota -1: unlimited).
std::optional<int> CpusFromCfsQuota(absl::string_view quota_us, absl::string_view period_us);

/// CPUs this process may run on: those of its affinity mask (taskset, cpusets), capped by
/// the CPU quota of its cgroup and of every cgroup above it (v2, or v1's cpu controller);
/// at least 1. What every "0 = all cores" thread setting of the project means.
int UsableCpuCount();

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_COMMON_CPU_COUNT_H_
