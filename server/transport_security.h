// The credentials posetransfer-server listens with: TLS (optionally requiring client
// certificates), or plaintext, which is only allowed on loopback unless asked for.
#ifndef POSETRANSFER_SERVER_TRANSPORT_SECURITY_H_
#define POSETRANSFER_SERVER_TRANSPORT_SECURITY_H_

#include <memory>
#include <string>

#include <grpcpp/security/auth_metadata_processor.h>
#include <grpcpp/security/server_credentials.h>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace posetransfer::server {

struct TransportSecurityOptions {
  /// PEM files of the server's certificate chain and private key; both or neither.
  std::string tls_cert_file, tls_key_file;
  /// PEM file of the CAs whose client certificates are accepted; when set, every client
  /// must present a valid (unexpired) certificate from one of them (mutual TLS).
  std::string tls_client_ca_file;
  /// Plaintext on a non-loopback address. Bearer tokens are refused then: they would
  /// cross the network readable.
  bool allow_insecure = false;
};

/// True for "127.x.x.x:port", "[::1]:port" and "localhost:port".
bool IsLoopbackAddress(absl::string_view address);

/// Credentials for `address`: TLS when a certificate is given; plaintext restricted to
/// loopback peers (gRPC's local credentials) on loopback addresses; plain insecure only
/// with allow_insecure. `auth` (may be null) checks every call. InvalidArgument for an
/// inconsistent configuration, NotFound for unreadable files.
absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> MakeServerCredentials(
    const TransportSecurityOptions& options, absl::string_view address,
    std::shared_ptr<grpc::AuthMetadataProcessor> auth);

}  // namespace posetransfer::server

#endif  // POSETRANSFER_SERVER_TRANSPORT_SECURITY_H_
