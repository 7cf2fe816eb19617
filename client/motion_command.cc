#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <system_error>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/bvh_writer.h"
#include "client/commands.h"
#include "client/input_mesh.h"
#include "client/pose_sources.h"
#include "client/progress_bar.h"
#include "client/response_conversion.h"
#include "client/result_writer.h"
#include "client/server_connection.h"
#include "pipeline/codec/draco_codec.h"
#include "pipeline/common/file_io.h"

namespace posetransfer::client {
namespace {

// ".obj" for "obj", ".obj" or the source "a/b.obj".
std::string Extension(const std::string& format_or_path) {
  const std::string lower = absl::AsciiStrToLower(format_or_path);
  const size_t dot = lower.find_last_of('.');
  return dot == std::string::npos ? "." + lower : lower.substr(dot);
}

// The motion's BVH: the source skeleton (+Y up) from the first frame, then every frame.
struct BvhRecorder {
  Eigen::Matrix3d to_y;
  std::optional<BvhSkeleton> skeleton;
  std::vector<BvhFrame> frames;
  int root = 0;

  absl::Status Add(const v1::TransferMotionFrame& frame) {
    if (!skeleton && frame.has_source_keypoints()) {
      absl::StatusOr<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> rest =
          KeypointPositions(frame.source_keypoints());
      if (!rest.ok()) return rest.status();
      const v1::Keypoints& k = frame.source_keypoints();
      skeleton = BvhSkeleton{{k.joint_names().begin(), k.joint_names().end()},
                             {k.parents().begin(), k.parents().end()},
                             *rest * to_y.transpose()};
      for (size_t j = 0; j < skeleton->parents.size(); ++j) {
        if (skeleton->parents[j] < 0) root = static_cast<int>(j);
      }
    }
    absl::StatusOr<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> result =
        KeypointPositions(frame.result_keypoints());
    if (!result.ok()) return result.status();
    if (!skeleton || root >= result->rows()) return absl::InternalError("the server sent no skeleton");
    frames.push_back({to_y * result->row(root).transpose(), RotationMatrices(frame.rotations().local())});
    return absl::OkStatus();
  }
};

}  // namespace

int RunMotion(const CliOptions& o, const std::vector<std::string>& args) {
  if (args.size() < 2 || o.out.empty()) {
    return Fail(kUsage, "usage: posetransfer motion SOURCE TARGET... -o OUT_DIR (see --help)");
  }
  const std::string ext = Extension(o.format.empty() ? args[0] : o.format);
  if (absl::Status s = CheckOutputPath("frame" + ext); !s.ok()) {
    return Fail(kUsage, absl::StrCat("--format: ", s.message()));
  }
  if (o.batch < 1 || o.batch > 256) return Fail(kUsage, "--batch must be in [1, 256]");
  if (!(o.fps > 0 && o.fps <= 1000)) return Fail(kUsage, "--fps must be in (0, 1000]");
  absl::StatusOr<InputMesh> source = ReadInputMesh(args[0]);
  if (!source.ok()) return Fail(kFile, std::string(source.status().message()));
  PoseReader reader;
  absl::StatusOr<std::vector<PoseSource>> poses =
      ExpandPoseSources(std::vector<std::string>(args.begin() + 1, args.end()), o.fps, reader);
  if (!poses.ok()) {
    return Fail(kFile, std::string(poses.status().message()));
  }
  std::error_code error;
  std::filesystem::create_directories(o.out, error);
  if (error) return Fail(kFile, absl::StrCat(o.out, ": ", error.message()));

  absl::StatusOr<std::unique_ptr<ServerConnection>> connection = ServerConnection::Create(o);
  if (!connection.ok()) return FailSetup(connection.status());
  ServerConnection& server = **connection;
  v1::TransferMotionRequest request;
  server.FillModel(*request.mutable_model());
  if (absl::Status s = FillUpload(source->mesh, {o.up, o.source_forward}, *request.mutable_source()); !s.ok()) {
    return Fail(kFile, absl::StrCat(args[0], ": ", s.message()));
  }
  if (absl::Status s = AttachRig(o.source_rig, o.joint_map, source->mesh.num_vertices(),
                                 /*source=*/true, *request.mutable_source());
      !s.ok()) {
    return Fail(kFile, std::string(s.message()));
  }
  request.mutable_options()->set_keep_source_orientation(o.keep_orientation);
  if (o.fit_steps != -1) request.mutable_options()->set_fit_steps(o.fit_steps);
  BvhRecorder bvh{pipeline::UpAxisToYUp(o.up)};
  std::optional<pipeline::AttributeValues> weights;  // dense, for the rig of new glTF frames
  const int total = static_cast<int>(poses->size());
  const int digits = std::max<int>(4, static_cast<int>(std::to_string(total - 1).size()));
  std::string model;
  std::string source_warning;      // FacingWarning of the source (frame 0)
  std::vector<int> unsure_poses;   // poses whose facing FacingIsUnsure
  ProgressBar bar(total, stderr);
  bar.Update(0);
  for (int start = 0; start < total; start += o.batch) {
    request.clear_targets();
    const int end = std::min(total, start + o.batch);
    for (int i = start; i < end; ++i) {
      absl::StatusOr<pipeline::Mesh> pose = reader.Read((*poses)[i]);
      if (!pose.ok()) return Fail(kFile, std::string(pose.status().message()));
      if (absl::Status s = FillUpload(*pose, {o.up, o.target_forward}, *request.add_targets()); !s.ok()) {
        return Fail(kFile, absl::StrCat((*poses)[i].path, ": ", s.message()));
      }
    }
    grpc::ClientContext context;
    server.Prepare(context);
    std::unique_ptr<grpc::ClientReader<v1::TransferMotionFrame>> stream =
        server.pose_transfer().TransferMotion(&context, request);
    v1::TransferMotionFrame frame;
    int received = 0;
    while (stream->Read(&frame)) {
      const int index = start + frame.index();
      if (frame.index() < 0 || index >= end) return Fail(kRefused, "the server sent a frame out of range");
      absl::StatusOr<pipeline::AttributedMesh> deformed = pipeline::DecodeDraco(frame.deformed_draco());
      if (!deformed.ok() || deformed->mesh.num_vertices() != source->mesh.num_vertices()) {
        return Fail(kRefused, "the server's answer does not match the source mesh");
      }
      const bool new_gltf = pipeline::IsGltfPath(ext) && !source->scene.has_value();
      if (new_gltf && frame.has_weights() && !weights.has_value()) {  // frame 0 of each call carries them
        absl::StatusOr<pipeline::AttributeValues> dense = DenseWeights(frame.weights());
        if (!dense.ok()) return Fail(kRefused, absl::StrCat("the server's weights: ", dense.status().message()));
        weights = *std::move(dense);
      }
      std::optional<pipeline::GltfRig> rig;
      if (new_gltf && weights.has_value()) {
        absl::StatusOr<pipeline::GltfRig> r = RigFromResponse(frame.result_keypoints(), *weights);
        if (!r.ok()) return Fail(kRefused, absl::StrCat("the server's rig: ", r.status().message()));
        rig = *std::move(r);
      }
      const std::string path = absl::StrFormat("%s/frame_%0*d%s", o.out, digits, index, ext);
      if (absl::Status s = WriteResultMesh(path, *source, deformed->mesh.V, rig ? &*rig : nullptr, o.up); !s.ok()) {
        return Fail(kFile, absl::StrCat(path, ": ", s.message()));
      }
      if (!o.bvh.empty()) {
        if (absl::Status s = bvh.Add(frame); !s.ok()) return Fail(kRefused, absl::StrCat("BVH: ", s.message()));
      }
      model = absl::StrCat(frame.model().name(), "/", frame.model().version());
      if (frame.has_source_facing() && source_warning.empty()) {
        source_warning = FacingWarning(frame.source_facing(), "the source", "--source_forward");
      }
      if (FacingIsUnsure(frame.target_facing())) unsure_poses.push_back(index);
      bar.Update(start + ++received);
    }
    if (const grpc::Status s = stream->Finish(); !s.ok()) {
      bar.Finish();
      return server.Fail(s);
    }
    if (received != end - start) return Fail(kRefused, "the server sent fewer frames than asked for");
  }
  bar.Finish();
  if (!o.bvh.empty()) {
    absl::StatusOr<std::string> text = FormatBvh(*bvh.skeleton, bvh.frames, 1.0 / o.fps);
    if (!text.ok()) return Fail(kRefused, absl::StrCat("BVH: ", text.status().message()));
    if (absl::Status s = pipeline::WriteFileAtomically(o.bvh, *text); !s.ok()) {
      return Fail(kFile, absl::StrCat(o.bvh, ": ", s.message()));
    }
  }
  std::printf("%s: %d frames of %s (model %s)%s\n", o.out.c_str(), total, args[0].c_str(), model.c_str(),
              o.bvh.empty() ? "" : absl::StrCat(", joint rotations in ", o.bvh).c_str());
  std::fflush(stdout);
  if (!source_warning.empty()) std::fprintf(stderr, "%s\n", source_warning.c_str());
  if (!unsure_poses.empty()) {
    std::sort(unsure_poses.begin(), unsure_poses.end());
    std::fprintf(stderr,
                 "warning: %zu of %d poses may face the other way (the model's facing estimate is "
                 "unsure: frames %s); if those frames are posed from behind, give the axis the "
                 "targets face with --target_forward\n",
                 unsure_poses.size(), total, absl::StrJoin(unsure_poses, ", ").c_str());
  }
  return kOk;
}

}  // namespace posetransfer::client
