#include "server/token_authenticator.h"

#include <sys/stat.h>

#include <cstdio>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "pipeline/common/file_io.h"
#include "pipeline/common/sha256.h"

namespace posetransfer::server {
namespace {

constexpr size_t kMinTokenLength = 16;
constexpr int64_t kMaxTokenFileBytes = 1 << 20;

// Inode, size and modification time: changes whenever the file is rewritten or replaced.
std::string FileIdentity(const std::string& path) {
  struct stat st;
  if (stat(path.c_str(), &st) != 0) return "";
  return absl::StrCat(st.st_ino, ":", st.st_size, ":", st.st_mtim.tv_sec, ".", st.st_mtim.tv_nsec);
}

absl::StatusOr<std::vector<std::string>> ReadDigests(const std::string& path) {
  absl::StatusOr<std::string> text = pipeline::ReadFileBytes(path, kMaxTokenFileBytes);
  if (!text.ok()) return text.status();
  std::vector<std::string> digests;
  int line_number = 0;
  for (absl::string_view line : absl::StrSplit(*text, '\n')) {
    ++line_number;
    line = absl::StripAsciiWhitespace(line.substr(0, line.find('#')));
    if (line.empty()) continue;
    if (line.size() < kMinTokenLength) {
      return absl::InvalidArgumentError(absl::StrCat(path, ": the token on line ", line_number, " is shorter than ",
                                                     kMinTokenLength, " characters"));
    }
    digests.push_back(pipeline::Sha256Hex(line));
  }
  if (digests.empty()) return absl::InvalidArgumentError(absl::StrCat(path, ": no tokens"));
  return digests;
}

// Equal-length strings compared without an early exit.
bool ConstantTimeEquals(absl::string_view a, absl::string_view b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

}  // namespace

absl::StatusOr<std::shared_ptr<TokenAuthenticator>> TokenAuthenticator::Create(Options options) {
  const std::string identity = FileIdentity(options.token_file);
  absl::StatusOr<std::vector<std::string>> digests = ReadDigests(options.token_file);
  if (!digests.ok()) return digests.status();
  std::shared_ptr<TokenAuthenticator> auth(new TokenAuthenticator(std::move(options)));
  absl::MutexLock lock(&auth->mu_);
  auth->digests_ = *std::move(digests);
  auth->file_identity_ = identity;
  auth->next_check_ = absl::Now() + auth->options_.recheck;
  return auth;
}

void TokenAuthenticator::ReloadIfChanged() {
  {
    absl::MutexLock lock(&mu_);
    const absl::Time now = absl::Now();
    if (now < next_check_) return;
    next_check_ = now + options_.recheck;
    if (FileIdentity(options_.token_file) == file_identity_) return;
  }
  const std::string identity = FileIdentity(options_.token_file);
  absl::StatusOr<std::vector<std::string>> digests = ReadDigests(options_.token_file);
  absl::MutexLock lock(&mu_);
  file_identity_ = identity;  // report a bad file once, not on every call
  if (!digests.ok()) {
    std::fprintf(stderr, "posetransfer-server: keeping the previous tokens: %s\n",
                 std::string(digests.status().message()).c_str());
    return;
  }
  digests_ = *std::move(digests);
  std::fprintf(stderr, "posetransfer-server: reloaded %zu tokens from %s\n", digests_.size(),
               options_.token_file.c_str());
}

bool TokenAuthenticator::Accepts(absl::string_view token) {
  ReloadIfChanged();
  const std::string digest = pipeline::Sha256Hex(token);
  absl::MutexLock lock(&mu_);
  bool match = false;
  for (const std::string& d : digests_) match |= ConstantTimeEquals(digest, d);
  return match;
}

grpc::Status TokenAuthenticator::Process(const InputMetadata& auth_metadata, grpc::AuthContext*,
                                         OutputMetadata* consumed_auth_metadata, OutputMetadata*) {
  const auto path = auth_metadata.find(":path");
  const absl::string_view method = path == auth_metadata.end()
                                       ? absl::string_view()
                                       : absl::string_view(path->second.data(), path->second.size());
  for (const std::string& m : options_.public_methods) {
    if (method == m || (absl::EndsWith(m, "/") && absl::StartsWith(method, m))) return grpc::Status::OK;
  }
  const auto header = auth_metadata.find("authorization");
  if (header != auth_metadata.end()) {
    absl::string_view value(header->second.data(), header->second.size());
    if (absl::ConsumePrefix(&value, "Bearer ") && Accepts(absl::StripAsciiWhitespace(value))) {
      consumed_auth_metadata->insert(std::make_pair(std::string(header->first.data(), header->first.size()),
                                                    std::string(header->second.data(), header->second.size())));
      return grpc::Status::OK;
    }
  }
  return grpc::Status(grpc::StatusCode::UNAUTHENTICATED,
                      "missing or invalid bearer token: send 'authorization: Bearer <token>'");
}

}  // namespace posetransfer::server
