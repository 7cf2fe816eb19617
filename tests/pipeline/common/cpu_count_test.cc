#include "pipeline/common/cpu_count.h"

#include <sched.h>

#include <thread>

#include <gtest/gtest.h>

namespace posetransfer::pipeline {
namespace {

TEST(CpuCount, CgroupV2CpuMaxRoundsTheQuotaUp) {
  EXPECT_EQ(CpusFromCpuMax("200000 100000"), 2);
  EXPECT_EQ(CpusFromCpuMax("150000 100000\n"), 2);
  EXPECT_EQ(CpusFromCpuMax("50000 100000"), 1);  // half a CPU still gets one thread
  EXPECT_EQ(CpusFromCpuMax("max 100000"), std::nullopt);
  EXPECT_EQ(CpusFromCpuMax(""), std::nullopt);
  EXPECT_EQ(CpusFromCpuMax("100000"), std::nullopt);
  EXPECT_EQ(CpusFromCpuMax("100000 0"), std::nullopt);
}

TEST(CpuCount, CgroupV1QuotaMinusOneIsUnlimited) {
  EXPECT_EQ(CpusFromCfsQuota("400000", "100000"), 4);
  EXPECT_EQ(CpusFromCfsQuota("-1", "100000"), std::nullopt);
  EXPECT_EQ(CpusFromCfsQuota("", ""), std::nullopt);
}

// Pinned to one CPU (what taskset does), the process counts one, whatever the host has.
TEST(CpuCount, FollowsTheAffinityMask) {
  cpu_set_t saved;
  ASSERT_EQ(sched_getaffinity(0, sizeof(saved), &saved), 0);
  const int all = UsableCpuCount();
  EXPECT_GE(all, 1);
  EXPECT_LE(all, CPU_COUNT(&saved));
  EXPECT_LE(all, static_cast<int>(std::thread::hardware_concurrency()));
  int first = 0;
  while (!CPU_ISSET(first, &saved)) ++first;
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(first, &one);
  ASSERT_EQ(sched_setaffinity(0, sizeof(one), &one), 0);
  EXPECT_EQ(UsableCpuCount(), 1);
  ASSERT_EQ(sched_setaffinity(0, sizeof(saved), &saved), 0);
  EXPECT_EQ(UsableCpuCount(), all);
}

}  // namespace
}  // namespace posetransfer::pipeline
