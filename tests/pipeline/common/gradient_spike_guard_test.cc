#include "pipeline/common/gradient_spike_guard.h"

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

namespace posetransfer::pipeline {
namespace {

TEST(GradientSpikeGuard, SkipsOneNormFarAboveTheMedian) {
  GradientSpikeGuard guard(/*factor=*/10, /*window=*/100, /*min_history=*/20);
  for (int i = 0; i < 30; ++i) EXPECT_TRUE(guard.Accept(0.3 + 0.01 * (i % 5)));
  EXPECT_TRUE(guard.Accept(2.5));  // 8x the median: a large but ordinary step
  EXPECT_FALSE(guard.Accept(23.0));
  EXPECT_NEAR(guard.last_median(), 0.32, 1e-12);
  EXPECT_TRUE(guard.Accept(0.31));
}

TEST(GradientSpikeGuard, NeverSkipsBeforeItHasAHistory) {
  GradientSpikeGuard guard(10, 100, 20);
  EXPECT_TRUE(guard.Accept(1e-3));
  for (int i = 0; i < 18; ++i) EXPECT_TRUE(guard.Accept(1000.0 * (i % 2)));
  EXPECT_EQ(guard.last_median(), 0.0);
}

TEST(GradientSpikeGuard, AcceptsALastingRiseOnceItFillsHalfTheWindow) {
  GradientSpikeGuard guard(10, /*window=*/40, 20);
  for (int i = 0; i < 40; ++i) ASSERT_TRUE(guard.Accept(0.1));
  int skipped = 0;
  bool accepted_again = false;
  for (int i = 0; i < 40 && !accepted_again; ++i) {
    accepted_again = guard.Accept(50.0);
    skipped += !accepted_again;
  }
  EXPECT_TRUE(accepted_again);
  EXPECT_EQ(skipped, 20);
}

TEST(GradientSpikeGuard, RejectsNonFiniteNormsWithoutRecordingThem) {
  GradientSpikeGuard guard(10, 100, 1);
  EXPECT_TRUE(guard.Accept(0.5));
  EXPECT_FALSE(guard.Accept(std::numeric_limits<double>::quiet_NaN()));
  EXPECT_FALSE(guard.Accept(std::numeric_limits<double>::infinity()));
  EXPECT_EQ(guard.History(), std::vector<double>{0.5});
}

TEST(GradientSpikeGuard, OffTakesEveryUpdate) {
  GradientSpikeGuard guard(0);
  for (int i = 0; i < 30; ++i) EXPECT_TRUE(guard.Accept(0.1));
  EXPECT_TRUE(guard.Accept(1e6));
  EXPECT_TRUE(guard.Accept(std::nan("")));
}

TEST(GradientSpikeGuard, ResetAndRestoreHistory) {
  GradientSpikeGuard guard(10, /*window=*/3, /*min_history=*/3);
  for (double n : {1.0, 2.0, 3.0, 4.0}) guard.Accept(n);
  EXPECT_EQ(guard.History(), (std::vector<double>{2.0, 3.0, 4.0}));

  GradientSpikeGuard resumed(10, 3, 3);
  resumed.Restore({9.0, 1.0, 2.0, 3.0});  // longer than the window: keeps the newest
  EXPECT_EQ(resumed.History(), (std::vector<double>{1.0, 2.0, 3.0}));
  EXPECT_FALSE(resumed.Accept(21.0));  // median 2
  EXPECT_TRUE(guard.Accept(21.0));     // median 3: the first guard was not changed

  resumed.Reset();
  EXPECT_TRUE(resumed.History().empty());
  EXPECT_TRUE(resumed.Accept(1e6));
}

}  // namespace
}  // namespace posetransfer::pipeline
