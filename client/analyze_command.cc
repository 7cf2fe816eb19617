#include <cstdio>

#include "absl/strings/str_cat.h"
#include "client/commands.h"
#include "client/input_mesh.h"
#include "client/response_conversion.h"
#include "client/rig_file.h"
#include "client/server_connection.h"
#include "client/weights_file.h"
#include "pipeline/codec/gltf_scene.h"

namespace posetransfer::client {

int RunAnalyze(const CliOptions& o, const std::vector<std::string>& args) {
  if (args.size() != 1 || o.out.empty()) {
    return Fail(kUsage, "usage: posetransfer analyze MESH -o OUT.glb (see --help)");
  }
  if (!pipeline::IsGltfPath(o.out)) return Fail(kUsage, "-o: analyze writes a rigged .glb or .gltf");
  if (!o.weights.empty()) {
    if (absl::Status s = CheckWeightsPath(o.weights); !s.ok()) return Fail(kUsage, absl::StrCat("--weights: ", s.message()));
  }
  absl::StatusOr<InputMesh> mesh = ReadInputMesh(args[0]);
  if (!mesh.ok()) return Fail(kFile, std::string(mesh.status().message()));

  absl::StatusOr<std::unique_ptr<ServerConnection>> connection = ServerConnection::Create(o);
  if (!connection.ok()) return FailSetup(connection.status());
  ServerConnection& server = **connection;
  v1::AnalyzeRequest request;
  server.FillModel(*request.mutable_model());
  if (absl::Status s = FillUpload(mesh->mesh, {o.up, o.forward}, *request.mutable_mesh()); !s.ok()) {
    return Fail(kFile, absl::StrCat(args[0], ": ", s.message()));
  }
  request.mutable_output()->set_weights_format(v1::WEIGHTS_FORMAT_DENSE);
  v1::AnalyzeResponse response;
  grpc::ClientContext context;
  server.Prepare(context);
  if (const grpc::Status s = server.pose_transfer().Analyze(&context, request, &response); !s.ok()) {
    return server.Fail(s);
  }
  absl::StatusOr<pipeline::GltfRig> rig = RigFromResponse(response.keypoints(), response.weights());
  if (!rig.ok() || rig->weights.rows() != mesh->mesh.num_vertices()) {
    return Fail(kRefused, "the server's rig does not match the mesh");
  }
  if (absl::Status s = pipeline::WriteGltf(o.out, mesh->mesh, &*rig, pipeline::UpAxisToYUp(o.up).cast<float>());
      !s.ok()) {
    return Fail(kFile, absl::StrCat(o.out, ": ", s.message()));
  }
  if (!o.weights.empty()) {
    if (absl::Status s = WriteWeightsFile(o.weights, rig->joint_names, rig->weights); !s.ok()) {
      return Fail(kFile, absl::StrCat(o.weights, ": ", s.message()));
    }
  }
  if (!o.rig_out.empty()) {
    const RigFile file{rig->joint_names, rig->joints, rig->joint_names, rig->weights};
    if (absl::Status s = WriteRigFile(o.rig_out, file); !s.ok()) {
      return Fail(kFile, absl::StrCat(o.rig_out, ": ", s.message()));
    }
  }
  std::printf("%s: %lld vertices rigged to %zu joints (model %s/%lld, %.0f ms on the server)\n",
              o.out.c_str(), static_cast<long long>(mesh->mesh.num_vertices()), rig->joint_names.size(),
              response.model().name().c_str(), static_cast<long long>(response.model().version()),
              response.timings().total_ms());
  std::fflush(stdout);
  if (const std::string w = FacingWarning(response.facing(), args[0], "--forward"); !w.empty()) {
    std::fprintf(stderr, "%s\n", w.c_str());
  }
  return kOk;
}

}  // namespace posetransfer::client
