#include "client/server_connection.h"

#include <chrono>

#include "absl/strings/str_cat.h"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"
#include "pipeline/common/file_io.h"
#include "pipeline/common/status_macros.h"

namespace posetransfer::client {

absl::StatusOr<std::unique_ptr<ServerConnection>> ServerConnection::Create(const CliOptions& options) {
  if (options.tls_cert.empty() != options.tls_key.empty()) {
    return absl::InvalidArgumentError("--tls_cert and --tls_key go together");
  }
  std::shared_ptr<grpc::ChannelCredentials> credentials = grpc::InsecureChannelCredentials();
  if (!options.tls_ca.empty() || !options.tls_cert.empty()) {
    grpc::SslCredentialsOptions ssl;
    if (!options.tls_ca.empty()) {
      PT_ASSIGN_OR_RETURN(const std::string ca, pipeline::ReadPemFile(options.tls_ca, "--tls_ca"));
      ssl.pem_root_certs = ca;
    }
    if (!options.tls_cert.empty()) {
      PT_ASSIGN_OR_RETURN(const std::string cert, pipeline::ReadPemFile(options.tls_cert, "--tls_cert"));
      PT_ASSIGN_OR_RETURN(const std::string key, pipeline::ReadPemFile(options.tls_key, "--tls_key"));
      ssl.pem_cert_chain = cert;
      ssl.pem_private_key = key;
    }
    credentials = grpc::SslCredentials(ssl);
  }
  return std::unique_ptr<ServerConnection>(new ServerConnection(options, std::move(credentials)));
}

ServerConnection::ServerConnection(const CliOptions& options,
                                   std::shared_ptr<grpc::ChannelCredentials> credentials)
    : options_(options) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(256 << 20);
  args.SetMaxSendMessageSize(256 << 20);
  channel_ = grpc::CreateCustomChannel(options.server, std::move(credentials), args);
  pose_transfer_ = v1::PoseTransfer::NewStub(channel_);
  health_ = grpc::health::v1::Health::NewStub(channel_);
}

void ServerConnection::Prepare(grpc::ClientContext& context) const {
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::milliseconds(static_cast<int64_t>(options_.deadline_seconds * 1e3)));
  // Plain metadata rather than call credentials: gRPC sends those only over TLS, and a
  // loopback server takes tokens over plaintext too.
  if (!options_.token.empty()) context.AddMetadata("authorization", "Bearer " + options_.token);
}

int ServerConnection::Fail(const grpc::Status& s) const {
  std::string field;
  google::rpc::Status details;
  google::rpc::BadRequest bad;
  if (details.ParseFromString(s.error_details()) && details.details_size() > 0 &&
      details.details(0).UnpackTo(&bad) && bad.field_violations_size() > 0) {
    field = absl::StrCat(" [field ", bad.field_violations(0).field(), "]");
  }
  const bool unavailable = s.error_code() == grpc::UNAVAILABLE || s.error_code() == grpc::DEADLINE_EXCEEDED;
  return client::Fail(unavailable ? kUnavailable : kRefused,
                      absl::StrCat("server at ", options_.server, ": ", s.error_message(), field,
                                   " (code ", s.error_code(), ")"));
}

int FailSetup(const absl::Status& status) {
  return Fail(status.code() == absl::StatusCode::kInvalidArgument ? kUsage : kFile,
              std::string(status.message()));
}

void ServerConnection::FillModel(v1::ModelSpec& spec) const {
  spec.set_name(options_.model);
  spec.set_version(options_.version);
}

}  // namespace posetransfer::client
