// The client's gRPC channel to posetransfer-server and the mapping of its answers to exit
// codes and messages.
#ifndef POSETRANSFER_CLIENT_SERVER_CONNECTION_H_
#define POSETRANSFER_CLIENT_SERVER_CONNECTION_H_

#include <memory>

#include <grpcpp/grpcpp.h>

#include "absl/status/statusor.h"
#include "client/cli_options.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "posetransfer/v1/posetransfer.grpc.pb.h"

namespace posetransfer::client {

class ServerConnection {
 public:
  /// NotFound / InvalidArgument when a TLS file cannot be read.
  static absl::StatusOr<std::unique_ptr<ServerConnection>> Create(const CliOptions& options);

  v1::PoseTransfer::Stub& pose_transfer() { return *pose_transfer_; }
  grpc::health::v1::Health::Stub& health() { return *health_; }

  /// Sets the options' deadline and the bearer token on a fresh context.
  void Prepare(grpc::ClientContext& context) const;

  /// Prints the server's message (with the field its BadRequest details name) and returns
  /// kUnavailable for UNAVAILABLE / DEADLINE_EXCEEDED, kRefused for everything else.
  int Fail(const grpc::Status& status) const;

  /// `model` of the options as a request's ModelSpec.
  void FillModel(v1::ModelSpec& spec) const;

 private:
  ServerConnection(const CliOptions& options, std::shared_ptr<grpc::ChannelCredentials> credentials);
  const CliOptions& options_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::PoseTransfer::Stub> pose_transfer_;
  std::unique_ptr<grpc::health::v1::Health::Stub> health_;
};

/// Prints why a connection could not be set up: kUsage for inconsistent flags, kFile for
/// unreadable TLS files.
int FailSetup(const absl::Status& status);

}  // namespace posetransfer::client

#endif  // POSETRANSFER_CLIENT_SERVER_CONNECTION_H_
