#include <cstdio>
#include <optional>
#include <string>

#include "absl/strings/str_cat.h"
#include "client/commands.h"
#include "client/input_mesh.h"
#include "client/response_conversion.h"
#include "client/result_writer.h"
#include "client/server_connection.h"
#include "client/weights_file.h"
#include "pipeline/codec/draco_codec.h"

namespace posetransfer::client {

int RunTransfer(const CliOptions& o, const std::vector<std::string>& args) {
  if (args.size() != 2 || o.out.empty()) {
    return Fail(kUsage, "usage: posetransfer transfer SOURCE TARGET -o OUT (see --help)");
  }
  if (absl::Status s = CheckOutputPath(o.out); !s.ok()) return Fail(kUsage, absl::StrCat("-o: ", s.message()));
  if (!o.weights.empty()) {
    if (absl::Status s = CheckWeightsPath(o.weights); !s.ok()) return Fail(kUsage, absl::StrCat("--weights: ", s.message()));
  }
  absl::StatusOr<InputMesh> source = ReadInputMesh(args[0]);
  if (!source.ok()) return Fail(kFile, std::string(source.status().message()));
  absl::StatusOr<InputMesh> target = ReadInputMesh(args[1]);
  if (!target.ok()) return Fail(kFile, std::string(target.status().message()));

  absl::StatusOr<std::unique_ptr<ServerConnection>> connection = ServerConnection::Create(o);
  if (!connection.ok()) return FailSetup(connection.status());
  ServerConnection& server = **connection;
  v1::TransferRequest request;
  server.FillModel(*request.mutable_model());
  if (absl::Status s = FillUpload(source->mesh, {o.up, o.source_forward}, *request.mutable_source()); !s.ok()) {
    return Fail(kFile, absl::StrCat(args[0], ": ", s.message()));
  }
  if (absl::Status s = FillUpload(target->mesh, {o.up, o.target_forward}, *request.mutable_target()); !s.ok()) {
    return Fail(kFile, absl::StrCat(args[1], ": ", s.message()));
  }
  if (absl::Status s = AttachRig(o.source_rig, o.joint_map, source->mesh.num_vertices(),
                                 /*source=*/true, *request.mutable_source());
      !s.ok()) {
    return Fail(kFile, std::string(s.message()));
  }
  if (absl::Status s = AttachRig(o.target_rig, o.joint_map, target->mesh.num_vertices(),
                                 /*source=*/false, *request.mutable_target());
      !s.ok()) {
    return Fail(kFile, std::string(s.message()));
  }
  request.mutable_options()->set_keep_source_orientation(o.keep_orientation);
  if (o.fit_steps != -1) request.mutable_options()->set_fit_steps(o.fit_steps);
  if (!o.weights.empty()) {
    request.mutable_options()->mutable_output()->set_weights_format(v1::WEIGHTS_FORMAT_DENSE);
  }
  v1::TransferResponse response;
  grpc::ClientContext context;
  server.Prepare(context);
  if (const grpc::Status s = server.pose_transfer().Transfer(&context, request, &response); !s.ok()) {
    return server.Fail(s);
  }

  absl::StatusOr<pipeline::AttributedMesh> deformed = pipeline::DecodeDraco(response.deformed_draco());
  if (!deformed.ok() || deformed->mesh.num_vertices() != source->mesh.num_vertices()) {
    return Fail(kRefused, "the server's answer does not match the source mesh");
  }
  // A new glTF file carries the predicted rig, posed like the result; the weights are
  // made dense once for it and for --weights.
  const bool new_gltf = pipeline::IsGltfPath(o.out) && !source->scene.has_value();
  pipeline::AttributeValues W;
  if (new_gltf || !o.weights.empty()) {
    absl::StatusOr<pipeline::AttributeValues> dense = DenseWeights(response.weights());
    if (!dense.ok()) return Fail(kRefused, absl::StrCat("the server's weights: ", dense.status().message()));
    W = *std::move(dense);
  }
  std::optional<pipeline::GltfRig> rig;
  if (new_gltf) {
    absl::StatusOr<pipeline::GltfRig> r = RigFromResponse(response.result_keypoints(), W);
    if (!r.ok()) return Fail(kRefused, absl::StrCat("the server's rig: ", r.status().message()));
    rig = *std::move(r);
  }
  if (absl::Status s = WriteResultMesh(o.out, *source, deformed->mesh.V, rig ? &*rig : nullptr, o.up); !s.ok()) {
    return Fail(kFile, absl::StrCat(o.out, ": ", s.message()));
  }
  if (!o.weights.empty()) {
    const std::vector<std::string> names(response.weights().joint_names().begin(),
                                         response.weights().joint_names().end());
    if (absl::Status s = WriteWeightsFile(o.weights, names, W); !s.ok()) {
      return Fail(kFile, absl::StrCat(o.weights, ": ", s.message()));
    }
  }
  if (!o.preview.empty()) {
    if (absl::Status s = WritePreview(o.preview, {source->mesh, target->mesh, deformed->mesh}, o.up); !s.ok()) {
      return Fail(kFile, absl::StrCat(o.preview, ": ", s.message()));
    }
  }
  std::printf("%s: %lld vertices in the pose of %s (model %s/%lld, %.0f ms on the server)\n",
              o.out.c_str(), static_cast<long long>(deformed->mesh.num_vertices()), args[1].c_str(),
              response.model().name().c_str(), static_cast<long long>(response.model().version()),
              response.timings().total_ms());
  std::fflush(stdout);
  struct Mesh {
    const v1::Facing* facing;
    const char *what, *flag;
  };
  for (const Mesh& m : {Mesh{&response.source_facing(), "the source", "--source_forward"},
                        Mesh{&response.target_facing(), "the target", "--target_forward"}}) {
    if (const std::string w = FacingWarning(*m.facing, m.what, m.flag); !w.empty()) {
      std::fprintf(stderr, "%s\n", w.c_str());
    }
  }
  return kOk;
}

}  // namespace posetransfer::client
