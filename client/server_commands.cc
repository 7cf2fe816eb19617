#include <cstdio>

#include "client/commands.h"
#include "client/server_connection.h"

namespace posetransfer::client {

int RunModels(const CliOptions& o, const std::vector<std::string>& args) {
  if (!args.empty()) return Fail(kUsage, "usage: posetransfer models (see --help)");
  absl::StatusOr<std::unique_ptr<ServerConnection>> connection = ServerConnection::Create(o);
  if (!connection.ok()) return FailSetup(connection.status());
  ServerConnection& server = **connection;
  v1::ListModelsResponse response;
  grpc::ClientContext context;
  server.Prepare(context);
  if (const grpc::Status s = server.pose_transfer().ListModels(&context, {}, &response); !s.ok()) {
    return server.Fail(s);
  }
  for (const v1::ModelStatus& m : response.models()) {
    // On disk, but the server has not come to load it yet (it loads one at a time).
    if (m.versions().empty()) std::printf("%s\tQUEUED\n", m.name().c_str());
    for (const v1::VersionStatus& v : m.versions()) {
      std::printf("%s/%lld\t%s\t%s\t%s%s\n", m.name().c_str(), static_cast<long long>(v.version()),
                  v1::VersionStatus::State_Name(v.state()).c_str(), v.skeleton().c_str(),
                  v.metrics_json().c_str(), v.reason().empty() ? "" : ("\t" + v.reason()).c_str());
    }
  }
  return kOk;
}

int RunHealth(const CliOptions& o, const std::vector<std::string>& args) {
  if (!args.empty()) return Fail(kUsage, "usage: posetransfer health [--model NAME] (see --help)");
  absl::StatusOr<std::unique_ptr<ServerConnection>> connection = ServerConnection::Create(o);
  if (!connection.ok()) return FailSetup(connection.status());
  ServerConnection& server = **connection;
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(o.model);
  grpc::health::v1::HealthCheckResponse response;
  grpc::ClientContext context;
  server.Prepare(context);
  if (const grpc::Status s = server.health().Check(&context, request, &response); !s.ok()) {
    return server.Fail(s);
  }
  std::printf("%s\n", grpc::health::v1::HealthCheckResponse::ServingStatus_Name(response.status()).c_str());
  return response.status() == grpc::health::v1::HealthCheckResponse::SERVING ? kOk : kUnavailable;
}

}  // namespace posetransfer::client
