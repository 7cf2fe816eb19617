#include "server/transport_security.h"

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "pipeline/common/file_io.h"
#include "pipeline/common/status_macros.h"

namespace posetransfer::server {
bool IsLoopbackAddress(absl::string_view address) {
  const size_t colon = address.rfind(':');
  const absl::string_view host = address.substr(0, colon == absl::string_view::npos ? address.size() : colon);
  return host == "localhost" || host == "[::1]" || absl::StartsWith(host, "127.");
}

absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> MakeServerCredentials(
    const TransportSecurityOptions& o, absl::string_view address,
    std::shared_ptr<grpc::AuthMetadataProcessor> auth) {
  if (o.tls_cert_file.empty() != o.tls_key_file.empty()) {
    return absl::InvalidArgumentError("--tls_cert and --tls_key go together");
  }
  std::shared_ptr<grpc::ServerCredentials> creds;
  if (!o.tls_cert_file.empty()) {
    grpc::SslServerCredentialsOptions ssl;
    grpc::SslServerCredentialsOptions::PemKeyCertPair pair;
    PT_ASSIGN_OR_RETURN(const std::string cert, pipeline::ReadPemFile(o.tls_cert_file, "--tls_cert"));
    PT_ASSIGN_OR_RETURN(const std::string key, pipeline::ReadPemFile(o.tls_key_file, "--tls_key"));
    pair.cert_chain = cert;
    pair.private_key = key;
    ssl.pem_key_cert_pairs.push_back(pair);
    if (!o.tls_client_ca_file.empty()) {
      PT_ASSIGN_OR_RETURN(const std::string ca, pipeline::ReadPemFile(o.tls_client_ca_file, "--tls_client_ca"));
      ssl.pem_root_certs = ca;
      ssl.client_certificate_request = GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY;
    }
    creds = grpc::SslServerCredentials(ssl);
  } else if (!o.tls_client_ca_file.empty()) {
    return absl::InvalidArgumentError("--tls_client_ca needs --tls_cert and --tls_key");
  } else if (IsLoopbackAddress(address)) {
    creds = grpc::experimental::LocalServerCredentials(LOCAL_TCP);  // loopback peers only
  } else if (!o.allow_insecure) {
    return absl::InvalidArgumentError(absl::StrCat(
        "plaintext on ", address, " would be reachable from the network: give --tls_cert and "
        "--tls_key, listen on a loopback address, or pass --allow_insecure"));
  } else if (auth != nullptr) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--auth_tokens on plaintext ", address, " would send tokens readable over the network: "
        "give --tls_cert and --tls_key, or listen on a loopback address"));
  } else {
    return grpc::InsecureServerCredentials();
  }
  if (auth != nullptr) creds->SetAuthMetadataProcessor(std::move(auth));
  return creds;
}

}  // namespace posetransfer::server
