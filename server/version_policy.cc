#include "server/version_policy.h"

#include "absl/strings/strip.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"

namespace posetransfer::server {

absl::StatusOr<VersionPolicy> VersionPolicy::Parse(absl::string_view text) {
  VersionPolicy p;
  if (text == "latest") return p;
  int64_t v = 0;
  if (absl::ConsumePrefix(&text, "pinned:") && absl::SimpleAtoi(text, &v) && v >= 1) {
    p.kind = Kind::kPinned;
    p.pinned = v;
    return p;
  }
  return absl::InvalidArgumentError(
      absl::StrCat("version policy '", text, "': use latest or pinned:N (N >= 1)"));
}

std::optional<int64_t> AspiredVersion(const VersionPolicy& policy,
                                      const std::set<int64_t>& candidates) {
  if (policy.kind == VersionPolicy::Kind::kPinned) {
    if (candidates.count(policy.pinned)) return policy.pinned;
    return std::nullopt;
  }
  if (candidates.empty()) return std::nullopt;
  return *candidates.rbegin();
}

std::optional<VersionAction> NextVersionAction(const VersionPolicy& policy,
                                               const std::set<int64_t>& candidates,
                                               const std::set<int64_t>& loaded) {
  const std::optional<int64_t> aspired = AspiredVersion(policy, candidates);
  if (!aspired) return std::nullopt;
  if (!loaded.count(*aspired)) return VersionAction{VersionAction::Kind::kLoad, *aspired};
  for (int64_t v : loaded) {
    if (v != *aspired) return VersionAction{VersionAction::Kind::kUnload, v};
  }
  return std::nullopt;
}

}  // namespace posetransfer::server
