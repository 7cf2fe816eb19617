#include "server/status_conversion.h"

#include <optional>
#include <string>

#include "absl/strings/cord.h"
#include "absl/strings/str_cat.h"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"

namespace posetransfer::server {
namespace {

constexpr char kFieldPayload[] = "type.googleapis.com/posetransfer.v1.Field";

}  // namespace

absl::Status WithField(const absl::Status& status, absl::string_view field) {
  if (status.ok()) return status;
  absl::Status out(status.code(), absl::StrCat(field, ": ", status.message()));
  out.SetPayload(kFieldPayload, absl::Cord(field));
  return out;
}

std::string FieldOf(const absl::Status& status) {
  const auto field = status.GetPayload(kFieldPayload);
  return field ? std::string(*field) : std::string();
}

grpc::Status ToGrpcStatus(const absl::Status& status) {
  if (status.ok()) return grpc::Status::OK;
  // absl and gRPC share the canonical code numbering.
  const auto code = static_cast<grpc::StatusCode>(status.code());
  const std::string message(status.message());
  const std::string field = FieldOf(status);
  if (field.empty()) return grpc::Status(code, message);
  google::rpc::BadRequest bad_request;
  auto* violation = bad_request.add_field_violations();
  violation->set_field(field);
  violation->set_description(message);
  google::rpc::Status details;
  details.set_code(static_cast<int>(code));
  details.set_message(message);
  details.add_details()->PackFrom(bad_request);
  return grpc::Status(code, message, details.SerializeAsString());
}

}  // namespace posetransfer::server
