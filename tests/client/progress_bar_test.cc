#include "client/progress_bar.h"

#include <gtest/gtest.h>

namespace posetransfer::client {
namespace {

TEST(FormatProgress, ShowsBarRateAndEta) {
  EXPECT_EQ(FormatProgress(0, 10, 0, 10), "[..........] 0/10 frames");
  EXPECT_EQ(FormatProgress(5, 10, 2.5, 10), "[#####.....] 5/10 frames  2.0/s  ETA 2s");
  EXPECT_EQ(FormatProgress(10, 10, 4, 10), "[##########] 10/10 frames  2.5/s");
  EXPECT_EQ(FormatProgress(12, 10, 1, 4), "[####] 12/10 frames  12.0/s");  // clamped bar
}

}  // namespace
}  // namespace posetransfer::client
