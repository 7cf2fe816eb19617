// posetransfer: the command-line client of posetransfer-server (no LibTorch).
//   posetransfer transfer SOURCE TARGET -o OUT [--weights W.csv] [--preview P.png]
//   posetransfer models
//   posetransfer health
// Exit codes: 0 ok, 2 usage, 3 input/output file, 4 the server refused the request,
// 5 the server is unavailable (unreachable, draining, deadline).
#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/flags/usage.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "pipeline/codec/draco_codec.h"
#include "pipeline/codec/mesh_file.h"
#include "pipeline/common/file_io.h"
#include "pipeline/geometry/canonical_frame.h"
#include "pipeline/render/rasterizer.h"
#include "posetransfer/v1/posetransfer.grpc.pb.h"

ABSL_FLAG(std::string, server, "127.0.0.1:50051", "posetransfer-server address");
ABSL_FLAG(std::string, o, "", "output mesh (.obj, .ply, .drc)");
ABSL_FLAG(std::string, model, "", "model name (default: the server's default)");
ABSL_FLAG(int64_t, version, 0, "model version (0 = newest)");
ABSL_FLAG(std::string, weights, "", "also write the source's skinning weights (CSV, V x K)");
ABSL_FLAG(std::string, preview, "", "also render source | target | result to this PNG");
ABSL_FLAG(std::string, up, "+y", "up axis of both inputs (+y, +z, -z, ...)");
ABSL_FLAG(bool, keep_orientation, false, "keep the source's global orientation");
ABSL_FLAG(double, deadline, 120, "seconds to wait for the server");

namespace posetransfer::client {
namespace {

enum ExitCode { kOk = 0, kUsage = 2, kFile = 3, kRefused = 4, kUnavailable = 5 };

int Fail(int code, const std::string& message) {
  std::fprintf(stderr, "posetransfer: %s\n", message.c_str());
  return code;
}

// The server's message, plus the field its BadRequest details name.
int FailRpc(const grpc::Status& s) {
  std::string field;
  google::rpc::Status details;
  google::rpc::BadRequest bad;
  if (details.ParseFromString(s.error_details()) && details.details_size() > 0 &&
      details.details(0).UnpackTo(&bad) && bad.field_violations_size() > 0) {
    field = absl::StrCat(" [field ", bad.field_violations(0).field(), "]");
  }
  const bool unavailable = s.error_code() == grpc::UNAVAILABLE ||
                           s.error_code() == grpc::DEADLINE_EXCEEDED;
  return Fail(unavailable ? kUnavailable : kRefused,
              absl::StrCat("server at ", absl::GetFlag(FLAGS_server), ": ", s.error_message(), field,
                           " (code ", s.error_code(), ")"));
}

std::shared_ptr<grpc::Channel> Channel() {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(256 << 20);
  args.SetMaxSendMessageSize(256 << 20);
  return grpc::CreateCustomChannel(absl::GetFlag(FLAGS_server), grpc::InsecureChannelCredentials(),
                                   args);
}

void SetDeadline(grpc::ClientContext& context) {
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::milliseconds(static_cast<int64_t>(absl::GetFlag(FLAGS_deadline) * 1e3)));
}

absl::StatusOr<pipeline::UpAxis> UpAxisFlag() {
  absl::StatusOr<pipeline::UpAxis> up = pipeline::ParseUpAxis(absl::GetFlag(FLAGS_up));
  if (!up.ok()) return absl::InvalidArgumentError(absl::StrCat("--up: ", up.status().message()));
  return up;
}

// The proto's axes 1..6 are pipeline::UpAxis in the same order.
v1::UpAxis ToProto(pipeline::UpAxis up) { return static_cast<v1::UpAxis>(static_cast<int>(up) + 1); }

// Reads a mesh file and encodes it for the wire in its file's vertex order (sequential
// Draco keeps it), so answers line up with the user's file.
absl::StatusOr<std::pair<pipeline::Mesh, std::string>> LoadForUpload(const std::string& path) {
  pipeline::DracoDecodeOptions options;
  options.limits.max_vertices = 2'000'000;
  absl::StatusOr<pipeline::AttributedMesh> m = pipeline::ReadMeshFile(path, options);
  if (!m.ok()) return absl::Status(m.status().code(), absl::StrCat(path, ": ", m.status().message()));
  absl::StatusOr<std::string> bytes = pipeline::EncodeDraco(m->mesh, {});
  if (!bytes.ok()) return absl::Status(bytes.status().code(), absl::StrCat(path, ": ", bytes.status().message()));
  return std::make_pair(std::move(m->mesh), *std::move(bytes));
}

// Source | target | result side by side, each turned +Y up, all at one scale.
absl::Status WritePreview(const std::string& path, const std::vector<pipeline::Mesh>& meshes,
                          pipeline::UpAxis up) {
  const Eigen::Matrix3f to_y = pipeline::UpAxisToYUp(up).cast<float>();
  constexpr int kTile = 360;
  pipeline::Image image(kTile * static_cast<int>(meshes.size()), kTile * 4 / 3);
  float height = 0;
  std::vector<pipeline::Mesh> upright = meshes;
  for (pipeline::Mesh& m : upright) {
    m.V = m.V * to_y.transpose();
    height = std::max(height, m.V.col(1).maxCoeff() - m.V.col(1).minCoeff());
  }
  const Eigen::Vector3f colors[] = {{0.55f, 0.65f, 0.85f}, {0.9f, 0.6f, 0.4f}, {0.5f, 0.8f, 0.5f}};
  for (size_t i = 0; i < upright.size(); ++i) {
    pipeline::TileView view;
    view.x = static_cast<int>(i) * kTile;
    view.width = kTile;
    view.height = image.height;
    view.color = colors[i % 3];
    view.world_height = 1.1f * height;
    pipeline::RenderMesh(upright[i], view, &image);
  }
  return pipeline::WritePng(image, path);
}

int Transfer(const std::vector<std::string>& args) {
  if (args.size() != 2 || absl::GetFlag(FLAGS_o).empty()) {
    return Fail(kUsage,
                "usage: posetransfer transfer SOURCE TARGET -o OUT [--weights W.csv] [--preview P.png]");
  }
  const std::string out = absl::GetFlag(FLAGS_o);
  if (!pipeline::MeshFormatFromPath(out).ok()) {
    return Fail(kUsage, absl::StrCat("-o ", out, ": use .obj, .ply or .drc"));
  }
  absl::StatusOr<pipeline::UpAxis> up = UpAxisFlag();
  if (!up.ok()) return Fail(kUsage, std::string(up.status().message()));
  auto source = LoadForUpload(args[0]);
  if (!source.ok()) return Fail(kFile, std::string(source.status().message()));
  auto target = LoadForUpload(args[1]);
  if (!target.ok()) return Fail(kFile, std::string(target.status().message()));

  v1::TransferRequest request;
  request.mutable_model()->set_name(absl::GetFlag(FLAGS_model));
  request.mutable_model()->set_version(absl::GetFlag(FLAGS_version));
  request.mutable_source()->set_draco(source->second);
  request.mutable_source()->set_up_axis(ToProto(*up));
  request.mutable_target()->set_draco(target->second);
  request.mutable_target()->set_up_axis(ToProto(*up));
  request.mutable_options()->set_keep_source_orientation(absl::GetFlag(FLAGS_keep_orientation));
  if (!absl::GetFlag(FLAGS_weights).empty()) {
    request.mutable_options()->mutable_output()->set_weights_format(v1::WEIGHTS_FORMAT_DENSE);
  }
  v1::TransferResponse response;
  grpc::ClientContext context;
  SetDeadline(context);
  const grpc::Status s = v1::PoseTransfer::NewStub(Channel())->Transfer(&context, request, &response);
  if (!s.ok()) return FailRpc(s);

  absl::StatusOr<pipeline::AttributedMesh> deformed =
      pipeline::DecodeDraco(response.deformed_draco());
  if (!deformed.ok() || deformed->mesh.num_vertices() != source->first.num_vertices()) {
    return Fail(kRefused, "the server's answer does not match the source mesh");
  }
  if (absl::Status w = pipeline::WriteMeshFile(out, *deformed); !w.ok()) {
    return Fail(kFile, absl::StrCat(out, ": ", w.message()));
  }
  if (const std::string path = absl::GetFlag(FLAGS_weights); !path.empty()) {
    const v1::SkinningWeights& w = response.weights();
    std::string csv = absl::StrCat(absl::StrJoin(w.joint_names(), ","), "\n");
    const int k = w.joint_names_size();
    for (int i = 0; i < w.num_vertices(); ++i) {
      for (int j = 0; j < k; ++j) absl::StrAppend(&csv, j ? "," : "", w.dense(i * k + j));
      csv += "\n";
    }
    if (absl::Status ws = pipeline::WriteFileAtomically(path, csv); !ws.ok()) {
      return Fail(kFile, absl::StrCat(path, ": ", ws.message()));
    }
  }
  if (const std::string path = absl::GetFlag(FLAGS_preview); !path.empty()) {
    if (absl::Status p = WritePreview(path, {source->first, target->first, deformed->mesh}, *up);
        !p.ok()) {
      return Fail(kFile, absl::StrCat(path, ": ", p.message()));
    }
  }
  std::printf("%s: %lld vertices in the pose of %s (model %s/%lld, %.0f ms on the server)\n",
              out.c_str(), static_cast<long long>(deformed->mesh.num_vertices()), args[1].c_str(),
              response.model().name().c_str(), static_cast<long long>(response.model().version()),
              response.timings().total_ms());
  return kOk;
}

int Models() {
  v1::ListModelsResponse response;
  grpc::ClientContext context;
  SetDeadline(context);
  const grpc::Status s = v1::PoseTransfer::NewStub(Channel())->ListModels(&context, {}, &response);
  if (!s.ok()) return FailRpc(s);
  for (const v1::ModelStatus& m : response.models()) {
    for (const v1::VersionStatus& v : m.versions()) {
      std::printf("%s/%lld\t%s\t%s\t%s%s\n", m.name().c_str(), static_cast<long long>(v.version()),
                  v1::VersionStatus::State_Name(v.state()).c_str(), v.skeleton().c_str(),
                  v.metrics_json().c_str(), v.reason().empty() ? "" : ("\t" + v.reason()).c_str());
    }
  }
  return kOk;
}

int Health() {
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(absl::GetFlag(FLAGS_model));
  grpc::health::v1::HealthCheckResponse response;
  grpc::ClientContext context;
  SetDeadline(context);
  const grpc::Status s = grpc::health::v1::Health::NewStub(Channel())->Check(&context, request, &response);
  if (!s.ok()) return FailRpc(s);
  const bool serving = response.status() == grpc::health::v1::HealthCheckResponse::SERVING;
  std::printf("%s\n", grpc::health::v1::HealthCheckResponse::ServingStatus_Name(response.status()).c_str());
  return serving ? kOk : kUnavailable;
}

}  // namespace
}  // namespace posetransfer::client

int main(int argc, char** argv) {
  absl::SetProgramUsageMessage(
      "posetransfer transfer SOURCE TARGET -o OUT | models | health  [--server host:port]");
  std::vector<char*> positional = absl::ParseCommandLine(argc, argv);
  std::vector<std::string> args(positional.begin() + 1, positional.end());
  if (args.empty()) {
    return posetransfer::client::Fail(2, "usage: posetransfer transfer|models|health ... (--help)");
  }
  const std::string command = args[0];
  args.erase(args.begin());
  if (command == "transfer") return posetransfer::client::Transfer(args);
  if (command == "models") return posetransfer::client::Models();
  if (command == "health") return posetransfer::client::Health();
  return posetransfer::client::Fail(2, "unknown command '" + command + "' (transfer, models, health)");
}
