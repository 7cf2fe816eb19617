// libFuzzer target for the request path: wire bytes -> TransferRequest -> decoded and
// checked meshes, rigs and output options -> the gRPC status a client would get.
// Built when the compiler is clang (scripts/test.sh --sanitize builds and runs it).
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"
#include "pipeline/skeleton/standard_trees.h"
#include "posetransfer/v1/posetransfer.pb.h"
#include "server/request_decoding.h"
#include "server/status_conversion.h"

namespace {

using posetransfer::server::DecodeMesh;
using posetransfer::server::ToGrpcStatus;

// Every refusal must be a bad-input code whose details (when present) parse and name a
// field of the request.
void CheckRefusal(const absl::Status& s) {
  if (s.code() != absl::StatusCode::kInvalidArgument &&
      s.code() != absl::StatusCode::kResourceExhausted) {
    std::abort();
  }
  const grpc::Status g = ToGrpcStatus(s);
  if (g.ok() || g.error_message().empty()) std::abort();
  if (!g.error_details().empty()) {
    google::rpc::Status details;
    google::rpc::BadRequest bad;
    if (!details.ParseFromString(g.error_details()) || details.details_size() != 1 ||
        !details.details(0).UnpackTo(&bad) || bad.field_violations_size() != 1 ||
        bad.field_violations(0).field().empty()) {
      std::abort();
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  posetransfer::v1::TransferRequest request;
  if (!request.ParseFromArray(data, static_cast<int>(size))) return 0;
  const posetransfer::server::RequestLimits limits{.max_mesh_bytes = 1 << 20, .max_vertices = 20000};
  for (const auto& [mesh, field] : {std::pair{&request.source(), "source"}, std::pair{&request.target(), "target"}}) {
    const auto decoded = DecodeMesh(*mesh, field, limits);
    if (!decoded.ok()) {
      CheckRefusal(decoded.status());
      continue;
    }
    if (!decoded->mesh.Validate({.max_vertices = limits.max_vertices}).ok()) {
      std::abort();  // a mesh that comes back must be one the pipeline can use
    }
    // A rig that comes back must be one the runner takes: every joint, finite; weights
    // of every vertex and joint, non-negative, rows summing to 1.
    const posetransfer::pipeline::KinematicTree& tree = posetransfer::pipeline::Humanoid24Tree();
    const int64_t v = decoded->mesh.num_vertices();
    const auto rig = posetransfer::server::DecodeRig(mesh->rig(), tree.joint_names(), tree.name(),
                                                     v, field[0] == 's', std::string(field) + ".rig");
    if (!rig.ok()) {
      CheckRefusal(rig.status());
      continue;
    }
    if (rig->joints && (rig->joints->rows() != 24 || !rig->joints->allFinite())) std::abort();
    if (rig->weights &&
        (rig->weights->rows() != v || rig->weights->cols() != 24 ||
         !rig->weights->allFinite() || (rig->weights->array() < 0).any() ||
         ((rig->weights->rowwise().sum().array() - 1.0f).abs() > 1e-3f).any())) {
      std::abort();
    }
  }
  const auto output = posetransfer::server::CheckOutput(request.options().output(), 24, "options.output");
  if (!output.ok()) {
    CheckRefusal(output.status());
  } else if (output->top_k < 1 || output->top_k > 24) {
    std::abort();
  }
  return 0;
}
