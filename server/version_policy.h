// The pure decision at the centre of hot reload (TF Serving's AspiredVersionPolicy):
// given the versions a model could serve and the ones it serves, what to do next.
#ifndef POSETRANSFER_SERVER_VERSION_POLICY_H_
#define POSETRANSFER_SERVER_VERSION_POLICY_H_

#include <cstdint>
#include <optional>
#include <set>
#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace posetransfer::server {

struct VersionPolicy {
  enum class Kind { kLatest, kPinned };
  Kind kind = Kind::kLatest;
  int64_t pinned = 0;  // the version kPinned serves

  /// "latest" or "pinned:N" (N >= 1). InvalidArgument otherwise.
  static absl::StatusOr<VersionPolicy> Parse(absl::string_view text);
};

struct VersionAction {
  enum class Kind { kLoad, kUnload };
  Kind kind;
  int64_t version;
  bool operator==(const VersionAction& o) const { return kind == o.kind && version == o.version; }
};

/// The version `policy` wants served, among `candidates` (complete versions on disk that
/// have not failed to load), or nullopt.
std::optional<int64_t> AspiredVersion(const VersionPolicy& policy,
                                      const std::set<int64_t>& candidates);

/// The next action for one model: load the aspired version while the old ones keep
/// serving; once it serves, unload the others (one at a time, lowest first). Nothing is
/// unloaded while no aspired version is loaded, so a model never goes dark because a new
/// version is bad or missing. nullopt when there is nothing to do.
std::optional<VersionAction> NextVersionAction(const VersionPolicy& policy,
                                               const std::set<int64_t>& candidates,
                                               const std::set<int64_t>& loaded);

}  // namespace posetransfer::server

#endif  // POSETRANSFER_SERVER_VERSION_POLICY_H_
