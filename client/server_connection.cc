#include "client/server_connection.h"

#include <chrono>

#include "absl/strings/str_cat.h"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"

namespace posetransfer::client {

ServerConnection::ServerConnection(const CliOptions& options) : options_(options) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(256 << 20);
  args.SetMaxSendMessageSize(256 << 20);
  channel_ = grpc::CreateCustomChannel(options.server, grpc::InsecureChannelCredentials(), args);
  pose_transfer_ = v1::PoseTransfer::NewStub(channel_);
  health_ = grpc::health::v1::Health::NewStub(channel_);
}

void ServerConnection::SetDeadline(grpc::ClientContext& context) const {
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::milliseconds(static_cast<int64_t>(options_.deadline_seconds * 1e3)));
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

void ServerConnection::FillModel(v1::ModelSpec& spec) const {
  spec.set_name(options_.model);
  spec.set_version(options_.version);
}

}  // namespace posetransfer::client
