// Bearer-token authentication of every call (gRPC's AuthMetadataProcessor, so it covers
// the PoseTransfer service, health and reflection alike).
//
// The token file holds one token per line ('#' starts a comment, blank lines are
// skipped, surrounding whitespace is trimmed; each token at least 16 characters). It is
// re-read when it changes (checked at most once per `recheck`); a file that becomes
// unreadable or invalid keeps the previous tokens and is reported on stderr. Only
// SHA-256 digests of the tokens are kept, and a presented token is compared against all
// of them in time that does not depend on where they differ.
#ifndef POSETRANSFER_SERVER_TOKEN_AUTHENTICATOR_H_
#define POSETRANSFER_SERVER_TOKEN_AUTHENTICATOR_H_

#include <memory>
#include <string>
#include <vector>

#include <grpcpp/security/auth_metadata_processor.h>

#include "absl/base/thread_annotations.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"

namespace posetransfer::server {

class TokenAuthenticator final : public grpc::AuthMetadataProcessor {
 public:
  struct Options {
    std::string token_file;
    /// Full method names ("/package.Service/Method") or service prefixes ending in '/'
    /// that need no token (e.g. "/grpc.health.v1.Health/").
    std::vector<std::string> public_methods;
    absl::Duration recheck = absl::Seconds(1);
  };

  /// NotFound when the file cannot be read, InvalidArgument when it holds no tokens or a
  /// token shorter than 16 characters.
  static absl::StatusOr<std::shared_ptr<TokenAuthenticator>> Create(Options options);

  /// True when `token` is one of the file's tokens (reloading the file if it changed).
  bool Accepts(absl::string_view token);

  // grpc::AuthMetadataProcessor: UNAUTHENTICATED unless the call's method is public or its
  // "authorization" metadata is "Bearer <a valid token>"; the header is consumed.
  bool IsBlocking() const override { return false; }
  grpc::Status Process(const InputMetadata& auth_metadata, grpc::AuthContext* context,
                       OutputMetadata* consumed_auth_metadata,
                       OutputMetadata* response_metadata) override;

 private:
  explicit TokenAuthenticator(Options options) : options_(std::move(options)) {}
  void ReloadIfChanged() ABSL_LOCKS_EXCLUDED(mu_);

  const Options options_;
  absl::Mutex mu_;
  std::vector<std::string> digests_ ABSL_GUARDED_BY(mu_);  // hex SHA-256 of each token
  std::string file_identity_ ABSL_GUARDED_BY(mu_);  // inode, size, mtime of what was read
  absl::Time next_check_ ABSL_GUARDED_BY(mu_);
};

}  // namespace posetransfer::server

#endif  // POSETRANSFER_SERVER_TOKEN_AUTHENTICATOR_H_
