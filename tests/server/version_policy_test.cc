#include "server/version_policy.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace posetransfer::server {
namespace {

using Kind = VersionAction::Kind;

TEST(VersionPolicy, ParsesLatestAndPinnedAndRefusesOthers) {
  EXPECT_EQ(VersionPolicy::Parse("latest")->kind, VersionPolicy::Kind::kLatest);
  const auto pinned = VersionPolicy::Parse("pinned:3");
  ASSERT_TRUE(pinned.ok());
  EXPECT_EQ(pinned->kind, VersionPolicy::Kind::kPinned);
  EXPECT_EQ(pinned->pinned, 3);
  for (const char* bad : {"", "newest", "pinned:", "pinned:0", "pinned:-1", "pinned:x"}) {
    EXPECT_EQ(VersionPolicy::Parse(bad).status().code(), absl::StatusCode::kInvalidArgument) << bad;
  }
}

TEST(VersionPolicy, LatestLoadsNewestBeforeUnloadingOld) {
  const VersionPolicy latest;
  EXPECT_EQ(NextVersionAction(latest, {1, 2}, {}), (VersionAction{Kind::kLoad, 2}));
  // Version 1 keeps serving until 2 is loaded.
  EXPECT_EQ(NextVersionAction(latest, {1, 2}, {1}), (VersionAction{Kind::kLoad, 2}));
  EXPECT_EQ(NextVersionAction(latest, {1, 2}, {1, 2}), (VersionAction{Kind::kUnload, 1}));
  EXPECT_EQ(NextVersionAction(latest, {1, 2}, {2}), std::nullopt);
}

TEST(VersionPolicy, NeverGoesDarkWhenNothingCanBeServed) {
  const VersionPolicy latest;
  // No candidate at all (e.g. the newest failed and the others vanished): keep serving.
  EXPECT_EQ(NextVersionAction(latest, {}, {3}), std::nullopt);
  // The newest good version is already loaded.
  EXPECT_EQ(NextVersionAction(latest, {2, 3}, {3}), std::nullopt);
}

TEST(VersionPolicy, PinnedServesOnlyItsVersion) {
  const VersionPolicy pinned = *VersionPolicy::Parse("pinned:2");
  EXPECT_EQ(NextVersionAction(pinned, {1, 2, 3}, {}), (VersionAction{Kind::kLoad, 2}));
  EXPECT_EQ(NextVersionAction(pinned, {1, 2, 3}, {2, 3}), (VersionAction{Kind::kUnload, 3}));
  EXPECT_EQ(NextVersionAction(pinned, {1, 3}, {1}), std::nullopt);
  EXPECT_EQ(AspiredVersion(pinned, {1, 3}), std::nullopt);
}

}  // namespace
}  // namespace posetransfer::server
