// The server in process, through real gRPC channels: every RPC, every error path, hot
// reload under load, draining on shutdown, health and /metrics.
#include "server/pose_transfer_server.h"

#include <unistd.h>

#include <atomic>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <thread>

#include <Eigen/Geometry>
#include <gmock/gmock.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <httplib.h>

#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "pipeline/codec/draco_codec.h"
#include "pipeline/codec/mesh_file.h"
#include "posetransfer/v1/posetransfer.grpc.pb.h"
#include "tests/testing/temp_paths.h"
#include "tests/testing/test_meshes.h"
#include "tests/testing/test_models.h"

namespace posetransfer::server {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// A tall icosphere (about humanoid proportions after canonicalisation).
pipeline::Mesh Body(int subdivisions) {
  pipeline::Mesh m = testing::Icosphere(subdivisions);
  m.V.col(1) *= 3.0f;
  return m;
}

std::string Draco(const pipeline::Mesh& m) { return *pipeline::EncodeDraco(m, {}); }

// A valid sequential lossless bitstream whose first x coordinate is NaN.
std::string DracoWithNan() {
  pipeline::Mesh m = Body(1);
  const float marker = 1234.5f;
  m.V(0, 0) = marker;
  std::string bytes = Draco(m);
  char pattern[4], nan[4];
  std::memcpy(pattern, &marker, 4);
  const float q = std::nanf("");
  std::memcpy(nan, &q, 4);
  const size_t at = bytes.find(std::string(pattern, 4));
  EXPECT_NE(at, std::string::npos);
  if (at != std::string::npos) bytes.replace(at, 4, std::string(nan, 4));
  return bytes;
}

v1::Mesh ProtoMesh(const std::string& draco) {
  v1::Mesh m;
  m.set_draco(draco);
  return m;
}

// The field named by the BadRequest details of `status`, or "".
std::string BadField(const grpc::Status& status) {
  google::rpc::Status details;
  if (!details.ParseFromString(status.error_details()) || details.details_size() == 0) return "";
  google::rpc::BadRequest bad;
  if (!details.details(0).UnpackTo(&bad) || bad.field_violations_size() == 0) return "";
  return bad.field_violations(0).field();
}

class ServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = testing::TestTempPath("server");
    fs::remove_all(root_);
    ASSERT_TRUE(testing::PublishTinyModel(root_, "humanoid").ok());
  }
  void TearDown() override {
    server_.reset();
    fs::remove_all(root_);
  }

  void Start(ServerOptions options = {}) {
    options.address = "127.0.0.1:0";
    options.model_root = root_;
    options.poll_interval = absl::Milliseconds(100);
    options.log_requests = false;
    options.torch_threads = 1;
    auto server = PoseTransferServer::Start(options);
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = *std::move(server);
    ASSERT_TRUE(server_->models().WaitForIdle(absl::Seconds(60)));
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(64 << 20);
    channel_ = grpc::CreateCustomChannel(absl::StrCat("127.0.0.1:", server_->port()),
                                         grpc::InsecureChannelCredentials(), args);
    stub_ = v1::PoseTransfer::NewStub(channel_);
  }

  v1::TransferRequest Request(const pipeline::Mesh& source, const pipeline::Mesh& target) {
    v1::TransferRequest r;
    *r.mutable_source() = ProtoMesh(Draco(source));
    *r.mutable_target() = ProtoMesh(Draco(target));
    return r;
  }

  grpc::Status Call(const v1::TransferRequest& request, v1::TransferResponse* response) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
    return stub_->Transfer(&context, request, response);
  }

  // Starts a long motion on another thread and returns once the server has admitted it.
  std::thread StartLongMotion(int targets, grpc::Status* status, int* frames) {
    std::thread t([this, targets, status, frames] {
      v1::TransferMotionRequest request;
      *request.mutable_source() = ProtoMesh(Draco(Body(3)));
      for (int i = 0; i < targets; ++i) *request.add_targets() = ProtoMesh(Draco(Body(3)));
      grpc::ClientContext context;
      auto reader = stub_->TransferMotion(&context, request);
      v1::TransferMotionFrame frame;
      while (reader->Read(&frame)) ++*frames;
      *status = reader->Finish();
    });
    while (server_->metrics().Value("posetransfer_in_flight_requests", {}) < 1) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return t;
  }

  std::string root_;
  std::unique_ptr<PoseTransferServer> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::PoseTransfer::Stub> stub_;
};

TEST_F(ServerTest, TransferKeepsSourceVertexOrderAndFaces) {
  Start();
  const pipeline::Mesh source = testing::Shuffled(Body(2), 7), target = Body(3);
  v1::TransferResponse response;
  ASSERT_TRUE(Call(Request(source, target), &response).ok());
  const auto deformed = pipeline::DecodeDraco(response.deformed_draco());
  ASSERT_TRUE(deformed.ok()) << deformed.status();
  EXPECT_EQ(deformed->mesh.num_vertices(), source.num_vertices());
  EXPECT_TRUE(deformed->mesh.F == source.F);
  EXPECT_TRUE(deformed->mesh.V.allFinite());
  EXPECT_EQ(response.model().name(), "humanoid");
  EXPECT_EQ(response.model().version(), 1);
  // Sparse top-4 weights by default: V x 4 entries whose rows sum to 1.
  const v1::SkinningWeights& w = response.weights();
  EXPECT_EQ(w.joint_names_size(), 24);
  EXPECT_EQ(w.top_k(), 4);
  ASSERT_EQ(w.weights_size(), source.num_vertices() * 4);
  for (int64_t i = 0; i < source.num_vertices(); ++i) {
    float sum = 0;
    for (int k = 0; k < 4; ++k) {
      sum += w.weights(static_cast<int>(i * 4 + k));
      EXPECT_LT(w.joints(static_cast<int>(i * 4 + k)), 24u);
    }
    EXPECT_NEAR(sum, 1.0f, 1e-5f);
  }
  EXPECT_EQ(response.source_keypoints().positions_size(), 24 * 3);
  EXPECT_EQ(response.target_keypoints().positions_size(), 24 * 3);
  EXPECT_EQ(response.result_keypoints().positions_size(), 24 * 3);
  EXPECT_EQ(response.rotations().local_size(), 24 * 9);
  EXPECT_GT(response.timings().total_ms(), 0);
  // Both facings were estimated: unit vectors on the floor (+Y up), with the facing
  // network's probabilities.
  for (const v1::Facing* f : {&response.source_facing(), &response.target_facing()}) {
    EXPECT_EQ(f->origin(), v1::Facing::ORIGIN_ESTIMATED);
    ASSERT_EQ(f->forward_size(), 3);
    EXPECT_NEAR(Eigen::Vector3f(f->forward().data()).norm(), 1.0f, 1e-5f);
    EXPECT_NEAR(f->forward(1), 0.0f, 1e-5f);
    EXPECT_GT(f->probability(), 0.0f);
    EXPECT_LE(f->probability() + f->opposite_probability(), 1.0f + 1e-5f);
  }
}

// The largest difference between two answers' target keypoints.
float LargestTargetKeypointMove(const v1::TransferResponse& a, const v1::TransferResponse& b) {
  EXPECT_EQ(a.target_keypoints().positions_size(), b.target_keypoints().positions_size());
  float moved = 0;
  for (int i = 0; i < a.target_keypoints().positions_size(); ++i) {
    moved = std::max(moved, std::abs(a.target_keypoints().positions(i) -
                                     b.target_keypoints().positions(i)));
  }
  return moved;
}

// options.fit_steps reaches the runner: a fit moves the target keypoints from those of
// the same request with 0 steps. Left unset, the server's default: 1 step (the runner's
// default), or none where the operator set --fit_steps 0.
TEST_F(ServerTest, FitStepsMoveTheTargetKeypoints) {
  Start();
  v1::TransferRequest request = Request(Body(2), Body(3));
  v1::TransferResponse by_default, none, one, five;
  ASSERT_TRUE(Call(request, &by_default).ok());
  for (auto [steps, response] : {std::pair{0, &none}, {1, &one}, {5, &five}}) {
    request.mutable_options()->set_fit_steps(steps);
    ASSERT_TRUE(Call(request, response).ok()) << steps;
  }
  ASSERT_EQ(five.target_keypoints().positions_size(), 24 * 3);
  EXPECT_GT(LargestTargetKeypointMove(five, none), 1e-5f);
  EXPECT_GT(LargestTargetKeypointMove(one, none), 1e-5f);
  EXPECT_EQ(LargestTargetKeypointMove(by_default, one), 0.0f);
  ServerOptions no_default_fit;
  no_default_fit.fit_steps = 0;
  Start(no_default_fit);  // replaces the server above
  request.mutable_options()->clear_fit_steps();
  ASSERT_TRUE(Call(request, &by_default).ok());
  EXPECT_EQ(LargestTargetKeypointMove(by_default, none), 0.0f);
}

// What a BVH exporter relies on: G_p turns each source bone p -> j into the result's bone,
// and L_j = G_parent^T G_j.
TEST_F(ServerTest, RotationsPoseTheSourceSkeletonIntoTheResult) {
  Start();
  v1::TransferResponse response;
  ASSERT_TRUE(Call(Request(Body(2), Body(3)), &response).ok());
  const v1::Keypoints& src = response.source_keypoints();
  const v1::Keypoints& out = response.result_keypoints();
  ASSERT_EQ(src.parents_size(), 24);
  EXPECT_EQ(src.parents(0), -1);
  const auto point = [](const v1::Keypoints& k, int j) {
    return Eigen::Vector3f(k.positions(3 * j), k.positions(3 * j + 1), k.positions(3 * j + 2));
  };
  const auto rotation = [](const google::protobuf::RepeatedField<float>& r, int j) {
    return Eigen::Matrix<float, 3, 3, Eigen::RowMajor>(r.data() + 9 * j);
  };
  for (int j = 1; j < 24; ++j) {
    const int p = src.parents(j);
    ASSERT_GE(p, 0);
    ASSERT_LT(p, j);
    const Eigen::Vector3f bone = point(src, j) - point(src, p);
    const Eigen::Vector3f posed = point(out, j) - point(out, p);
    const Eigen::Matrix3f G_p = rotation(response.rotations().global(), p);
    EXPECT_LT((G_p * bone - posed).norm(), 1e-3f * bone.norm() + 1e-5f) << "joint " << j;
    const Eigen::Matrix3f L_j = G_p.transpose() * rotation(response.rotations().global(), j);
    EXPECT_TRUE(L_j.isApprox(rotation(response.rotations().local(), j), 1e-4f)) << "joint " << j;
  }
}

// A known forward axis replaces the facing estimate: the same character turned 90 degrees
// about +Y and said to face +X gets the turned keypoints of the +Z-facing original. (A
// real character: the networks' surface points turn with a shape, but a turned body of
// revolution, such as Body(), is the same shape, whose points no order ties to the turn.)
TEST_F(ServerTest, ForwardAxisMakesAnalysisFollowTheTurn) {
  Start();
  absl::StatusOr<pipeline::AttributedMesh> read =
      pipeline::ReadMeshFile(testing::RealDevPath("19_src.obj"));
  ASSERT_TRUE(read.ok()) << read.status();
  const pipeline::Mesh mesh = read->mesh;
  pipeline::Mesh turned = mesh;
  const Eigen::Matrix3f R = Eigen::AngleAxisf(M_PI / 2, Eigen::Vector3f::UnitY()).toRotationMatrix();
  turned.V = mesh.V * R.transpose();  // +Z -> +X
  const auto analyze = [&](const pipeline::Mesh& m, v1::UpAxis forward, v1::AnalyzeResponse* out) {
    v1::AnalyzeRequest request;
    *request.mutable_mesh() = ProtoMesh(Draco(m));
    request.mutable_mesh()->set_forward_axis(forward);
    grpc::ClientContext context;
    return stub_->Analyze(&context, request, out);
  };
  v1::AnalyzeResponse a, b;
  ASSERT_TRUE(analyze(mesh, v1::UP_AXIS_PLUS_Z, &a).ok());
  ASSERT_TRUE(analyze(turned, v1::UP_AXIS_PLUS_X, &b).ok());
  // The answer says which facing it took: the one given.
  EXPECT_EQ(b.facing().origin(), v1::Facing::ORIGIN_GIVEN);
  ASSERT_EQ(b.facing().forward_size(), 3);
  EXPECT_LT((Eigen::Vector3f(b.facing().forward().data()) - Eigen::Vector3f::UnitX()).norm(), 1e-6f);
  EXPECT_EQ(b.facing().probability(), 1.0f);
  EXPECT_EQ(b.facing().opposite_probability(), 0.0f);
  ASSERT_EQ(a.keypoints().positions_size(), b.keypoints().positions_size());
  for (int j = 0; j < a.keypoints().positions_size() / 3; ++j) {
    const Eigen::Vector3f pa(a.keypoints().positions().data() + 3 * j);
    const Eigen::Vector3f pb(b.keypoints().positions().data() + 3 * j);
    EXPECT_LT((R * pa - pb).norm(), 1e-3f) << "joint " << j;
  }
  // The hint is what decides: the same mesh said to face -Z gets other keypoints.
  v1::AnalyzeResponse back;
  ASSERT_TRUE(analyze(mesh, v1::UP_AXIS_MINUS_Z, &back).ok());
  float moved = 0;
  for (int i = 0; i < a.keypoints().positions_size(); ++i) {
    moved = std::max(moved, std::abs(a.keypoints().positions(i) - back.keypoints().positions(i)));
  }
  EXPECT_GT(moved, 1e-3f);
  // Forward along up is refused, naming the field.
  v1::AnalyzeResponse c;
  const grpc::Status s = analyze(mesh, v1::UP_AXIS_MINUS_Y, &c);
  EXPECT_EQ(s.error_code(), grpc::INVALID_ARGUMENT);
  EXPECT_EQ(BadField(s), "mesh.forward_axis");
}

TEST_F(ServerTest, DenseWeightsAndRepeatedSourcesHitTheCache) {
  Start();
  v1::TransferRequest request = Request(Body(2), Body(2));
  request.mutable_options()->mutable_output()->set_weights_format(v1::WEIGHTS_FORMAT_DENSE);
  v1::TransferResponse first, second;
  ASSERT_TRUE(Call(request, &first).ok());
  ASSERT_TRUE(Call(request, &second).ok());
  EXPECT_FALSE(first.timings().source_cache_hit());
  EXPECT_TRUE(second.timings().source_cache_hit());
  EXPECT_EQ(first.deformed_draco(), second.deformed_draco());
  const int64_t n = Body(2).num_vertices();
  ASSERT_EQ(first.weights().dense_size(), n * 24);
  for (int64_t i = 0; i < n; ++i) {
    float sum = 0;
    for (int k = 0; k < 24; ++k) sum += first.weights().dense(static_cast<int>(i * 24 + k));
    EXPECT_NEAR(sum, 1.0f, 1e-5f);
  }
}

// Keypoints message of `positions` (K x 3 floats, the order of `names`) in reverse order,
// as a rig's joints may come in any order.
v1::Keypoints ReversedJoints(const v1::Keypoints& keypoints) {
  v1::Keypoints out;
  for (int j = keypoints.joint_names_size() - 1; j >= 0; --j) {
    out.add_joint_names(keypoints.joint_names(j));
    for (int c = 0; c < 3; ++c) out.add_positions(keypoints.positions(3 * j + c));
  }
  return out;
}

// A source's rig (joints and weights) and a target's (joints) replace what the model reads
// of them: the answer returns them, says the facings came from them, makes no surface fit
// for the rigged target, and keeps the rigged source's analysis apart from the plain one's
// in the cache.
TEST_F(ServerTest, RigsReplaceTheDetectedKeypointsAndWeights) {
  Start();
  const pipeline::Mesh source = Body(2), target = testing::Shuffled(Body(2), 3);
  v1::TransferRequest plain = Request(source, target);
  plain.mutable_options()->mutable_output()->set_weights_format(v1::WEIGHTS_FORMAT_DENSE);
  v1::TransferResponse detected;
  ASSERT_TRUE(Call(plain, &detected).ok());

  v1::TransferRequest rigged = plain;
  v1::Rig& source_rig = *rigged.mutable_source()->mutable_rig();
  *source_rig.mutable_joints() = ReversedJoints(detected.source_keypoints());
  for (float& p : *source_rig.mutable_joints()->mutable_positions()) p += 0.01f;
  // Each vertex wholly on one of three joints, named in an order of the rig's own.
  const std::vector<std::string> names = {"left_knee", "spine1", "head"};
  v1::SkinningWeights& w = *source_rig.mutable_weights();
  for (const std::string& n : names) w.add_joint_names(n);
  w.set_num_vertices(static_cast<int32_t>(source.num_vertices()));
  w.set_top_k(1);
  for (int64_t i = 0; i < source.num_vertices(); ++i) {
    w.add_joints(static_cast<uint32_t>(i % 3));
    w.add_weights(1.0f);
  }
  *rigged.mutable_target()->mutable_rig()->mutable_joints() = detected.target_keypoints();
  for (float& p : *rigged.mutable_target()->mutable_rig()->mutable_joints()->mutable_positions()) {
    p *= 1.1f;
  }
  v1::TransferResponse given, again;
  ASSERT_TRUE(Call(rigged, &given).ok());
  const v1::Keypoints& names_order = detected.source_keypoints();
  ASSERT_EQ(given.source_keypoints().positions_size(), 24 * 3);
  for (int i = 0; i < 24 * 3; ++i) {
    EXPECT_NEAR(given.source_keypoints().positions(i), names_order.positions(i) + 0.01f, 1e-5f);
    EXPECT_NEAR(given.target_keypoints().positions(i),
                detected.target_keypoints().positions(i) * 1.1f, 1e-5f);  // no fit
  }
  std::vector<int> column;
  for (const std::string& n : names) {
    column.push_back(static_cast<int>(
        std::find(names_order.joint_names().begin(), names_order.joint_names().end(), n) -
        names_order.joint_names().begin()));
  }
  ASSERT_EQ(given.weights().dense_size(), source.num_vertices() * 24);
  for (int64_t i = 0; i < source.num_vertices(); ++i) {
    for (int k = 0; k < 24; ++k) {
      EXPECT_EQ(given.weights().dense(static_cast<int>(i * 24 + k)), k == column[i % 3] ? 1.0f : 0.0f)
          << i << " " << k;
    }
  }
  EXPECT_EQ(given.source_facing().origin(), v1::Facing::ORIGIN_RIG);
  EXPECT_EQ(given.target_facing().origin(), v1::Facing::ORIGIN_RIG);
  const auto deformed = pipeline::DecodeDraco(given.deformed_draco());
  ASSERT_TRUE(deformed.ok()) << deformed.status();
  EXPECT_TRUE(deformed->mesh.V.allFinite());
  EXPECT_NE(given.deformed_draco(), detected.deformed_draco());

  // The cache: the rigged source is found again under its rig, and the same mesh without
  // one is the plain analysis.
  EXPECT_FALSE(given.timings().source_cache_hit());
  ASSERT_TRUE(Call(rigged, &again).ok());
  EXPECT_TRUE(again.timings().source_cache_hit());
  EXPECT_EQ(again.deformed_draco(), given.deformed_draco());
  ASSERT_TRUE(Call(plain, &again).ok());
  EXPECT_TRUE(again.timings().source_cache_hit());
  EXPECT_EQ(again.deformed_draco(), detected.deformed_draco());
}

TEST_F(ServerTest, AnalyzeReturnsKeypointsAndWeights) {
  Start();
  v1::AnalyzeRequest request;
  *request.mutable_mesh() = ProtoMesh(Draco(Body(2)));
  request.mutable_mesh()->set_up_axis(v1::UP_AXIS_PLUS_Z);
  request.mutable_output()->set_top_k(2);
  v1::AnalyzeResponse response;
  grpc::ClientContext context;
  ASSERT_TRUE(stub_->Analyze(&context, request, &response).ok());
  EXPECT_EQ(response.keypoints().positions_size(), 24 * 3);
  EXPECT_EQ(response.weights().weights_size(), Body(2).num_vertices() * 2);
}

TEST_F(ServerTest, TransferMotionStreamsOneFramePerTargetInOrder) {
  Start();
  v1::TransferMotionRequest request;
  *request.mutable_source() = ProtoMesh(Draco(Body(2)));
  for (int i = 0; i < 3; ++i) *request.add_targets() = ProtoMesh(Draco(Body(1 + i)));
  grpc::ClientContext context;
  auto reader = stub_->TransferMotion(&context, request);
  v1::TransferMotionFrame frame;
  int count = 0;
  while (reader->Read(&frame)) {
    EXPECT_EQ(frame.index(), count);
    EXPECT_EQ(frame.weights().weights_size() > 0, count == 0);
    // The source's facing with frame 0 only, like its weights; each target's every frame.
    EXPECT_EQ(frame.has_source_facing(), count == 0);
    EXPECT_EQ(frame.target_facing().forward_size(), 3);
    EXPECT_EQ(pipeline::DecodeDraco(frame.deformed_draco())->mesh.num_vertices(),
              Body(2).num_vertices());
    ++count;
  }
  EXPECT_TRUE(reader->Finish().ok());
  EXPECT_EQ(count, 3);
}

TEST_F(ServerTest, BadInputGetsTheRightCodeAndNamesTheField) {
  ServerOptions options;
  options.limits.max_vertices = 700;
  options.limits.max_targets_per_motion = 2;
  Start(options);
  const std::string good = Draco(Body(2));
  struct Case {
    std::string name, source, target;
    grpc::StatusCode code;
    std::string field;
  };
  const std::string corrupt = good.substr(0, good.size() / 2) + std::string(64, '\x5a');
  const std::vector<Case> cases = {
      {"corrupt", corrupt, good, grpc::INVALID_ARGUMENT, "source.draco"},
      {"garbage", "not draco at all", good, grpc::INVALID_ARGUMENT, "source.draco"},
      {"empty", "", good, grpc::INVALID_ARGUMENT, "source.draco"},
      {"nan", good, DracoWithNan(), grpc::INVALID_ARGUMENT, "target.draco"},
      {"too large", Draco(Body(4)), good, grpc::RESOURCE_EXHAUSTED, "source.draco"},
  };
  for (const Case& c : cases) {
    v1::TransferRequest request;
    *request.mutable_source() = ProtoMesh(c.source);
    *request.mutable_target() = ProtoMesh(c.target);
    v1::TransferResponse response;
    const grpc::Status s = Call(request, &response);
    EXPECT_EQ(s.error_code(), c.code) << c.name << ": " << s.error_message();
    EXPECT_EQ(BadField(s), c.field) << c.name;
    EXPECT_THAT(s.error_message(), HasSubstr(c.field)) << c.name;
  }
  v1::TransferRequest request = Request(Body(2), Body(2));
  v1::TransferResponse response;
  request.mutable_source()->set_up_axis(static_cast<v1::UpAxis>(42));
  EXPECT_EQ(BadField(Call(request, &response)), "source.up_axis");
  request = Request(Body(2), Body(2));
  request.mutable_options()->mutable_output()->set_top_k(25);
  grpc::Status s = Call(request, &response);
  EXPECT_EQ(s.error_code(), grpc::INVALID_ARGUMENT);
  EXPECT_EQ(BadField(s), "options.output.top_k");
  request = Request(Body(2), Body(2));
  request.mutable_options()->mutable_output()->set_position_bits(3);
  EXPECT_EQ(BadField(Call(request, &response)), "options.output.position_bits");
  request = Request(Body(2), Body(2));
  for (int steps : {100000, -1}) {
    request.mutable_options()->set_fit_steps(steps);
    s = Call(request, &response);
    EXPECT_EQ(s.error_code(), grpc::INVALID_ARGUMENT);
    EXPECT_EQ(BadField(s), "options.fit_steps");
    EXPECT_THAT(s.error_message(), HasSubstr("0 (no fit) to 200"));
  }

  // Rigs: each fault names the rig's field.
  v1::TransferResponse plain;
  ASSERT_TRUE(Call(Request(Body(2), Body(2)), &plain).ok());
  const int32_t vertices = static_cast<int32_t>(Body(2).num_vertices());
  struct RigCase {
    std::string name;
    std::function<void(v1::TransferRequest&)> damage;
    std::string field, says;
  };
  auto dense = [&](v1::TransferRequest& r, float value) {
    v1::SkinningWeights& w = *r.mutable_source()->mutable_rig()->mutable_weights();
    w.add_joint_names("pelvis");
    w.set_num_vertices(vertices);
    for (int i = 0; i < vertices; ++i) w.add_dense(value);
  };
  // The source's rig joints, starting as the plain answer's keypoints.
  auto source_joints = [&](v1::TransferRequest& r) -> v1::Keypoints& {
    v1::Keypoints& k = *r.mutable_source()->mutable_rig()->mutable_joints();
    k = plain.source_keypoints();
    return k;
  };
  const std::vector<RigCase> rig_cases = {
      {"unknown joint", [&](v1::TransferRequest& r) { source_joints(r).set_joint_names(3, "tail"); },
       "source.rig.joints", "unknown joint 'tail'"},
      {"missing joint",
       [&](v1::TransferRequest& r) {
         v1::Keypoints& k = *r.mutable_target()->mutable_rig()->mutable_joints();
         k = plain.target_keypoints();
         k.mutable_joint_names()->RemoveLast();
         for (int c = 0; c < 3; ++c) k.mutable_positions()->RemoveLast();
       },
       "target.rig.joints", "missing right_hand"},
      {"joint twice", [&](v1::TransferRequest& r) { source_joints(r).set_joint_names(1, "pelvis"); },
       "source.rig.joints", "given twice"},
      {"nan joint", [&](v1::TransferRequest& r) { source_joints(r).set_positions(4, std::nanf("")); },
       "source.rig.joints", "NaN"},
      {"too few positions",
       [&](v1::TransferRequest& r) { source_joints(r).mutable_positions()->RemoveLast(); },
       "source.rig.joints", "3 (x, y, z) per joint"},
      {"target weights",
       [&](v1::TransferRequest& r) {
         *r.mutable_target()->mutable_rig()->mutable_weights() = plain.weights();
       },
       "target.rig.weights", "send its joints only"},
      {"vertex count",
       [&](v1::TransferRequest& r) {
         *r.mutable_source()->mutable_rig()->mutable_weights() = plain.weights();
         r.mutable_source()->mutable_rig()->mutable_weights()->set_num_vertices(vertices + 1);
       },
       "source.rig.weights", "num_vertices"},
      {"rows not summing to 1", [&](v1::TransferRequest& r) { dense(r, 0.5f); },
       "source.rig.weights", "not 1"},
      {"negative weight", [&](v1::TransferRequest& r) { dense(r, -1.0f); }, "source.rig.weights",
       "negative"},
      {"sparse index out of range",
       [&](v1::TransferRequest& r) {
         *r.mutable_source()->mutable_rig()->mutable_weights() = plain.weights();
         r.mutable_source()->mutable_rig()->mutable_weights()->set_joints(5, 24);
       },
       "source.rig.weights", "out of range"},
      {"dense and sparse",
       [&](v1::TransferRequest& r) {
         *r.mutable_source()->mutable_rig()->mutable_weights() = plain.weights();
         r.mutable_source()->mutable_rig()->mutable_weights()->add_dense(1.0f);
       },
       "source.rig.weights", "either dense"},
  };
  for (const RigCase& c : rig_cases) {
    request = Request(Body(2), Body(2));
    c.damage(request);
    s = Call(request, &response);
    EXPECT_EQ(s.error_code(), grpc::INVALID_ARGUMENT) << c.name << ": " << s.error_message();
    EXPECT_EQ(BadField(s), c.field) << c.name;
    EXPECT_THAT(s.error_message(), HasSubstr(c.says)) << c.name;
  }

  request = Request(Body(2), Body(2));
  request.mutable_model()->set_name("dragon");
  s = Call(request, &response);
  EXPECT_EQ(s.error_code(), grpc::NOT_FOUND);
  EXPECT_THAT(s.error_message(), HasSubstr("humanoid"));  // says what exists
  request.mutable_model()->set_name("humanoid");
  request.mutable_model()->set_version(9);
  EXPECT_EQ(Call(request, &response).error_code(), grpc::NOT_FOUND);

  v1::TransferMotionRequest motion;
  *motion.mutable_source() = ProtoMesh(good);
  for (int i = 0; i < 3; ++i) *motion.add_targets() = ProtoMesh(good);
  grpc::ClientContext context;
  auto reader = stub_->TransferMotion(&context, motion);
  v1::TransferMotionFrame frame;
  EXPECT_FALSE(reader->Read(&frame));
  s = reader->Finish();
  EXPECT_EQ(s.error_code(), grpc::RESOURCE_EXHAUSTED);
  EXPECT_EQ(BadField(s), "targets");

  v1::GetModelStatusRequest status_request;
  status_request.set_name("dragon");
  v1::ModelStatus status;
  grpc::ClientContext status_context;
  EXPECT_EQ(stub_->GetModelStatus(&status_context, status_request, &status).error_code(),
            grpc::NOT_FOUND);
}

TEST_F(ServerTest, FullQueueIsResourceExhaustedAndDeadlinesAreHonoured) {
  ServerOptions options;
  options.worker_threads = 1;
  options.queue_depth = 0;
  Start(options);
  grpc::Status motion_status;
  int frames = 0;
  std::thread motion = StartLongMotion(100, &motion_status, &frames);
  v1::TransferResponse response;
  const grpc::Status busy = Call(Request(Body(2), Body(2)), &response);
  EXPECT_EQ(busy.error_code(), grpc::RESOURCE_EXHAUSTED) << busy.error_message();
  motion.join();
  EXPECT_TRUE(motion_status.ok()) << motion_status.error_message();
  EXPECT_EQ(frames, 100);

  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::microseconds(1));
  EXPECT_EQ(stub_->Transfer(&context, Request(Body(4), Body(4)), &response).error_code(),
            grpc::DEADLINE_EXCEEDED);
}

// Regression: the manager's thread reported a finished load to a server whose manager
// was being destroyed (a null dereference when a server went away during its first load).
TEST_F(ServerTest, CanBeDestroyedWhileModelsLoad) {
  for (int i = 0; i < 20; ++i) {
    ServerOptions options;
    options.address = "127.0.0.1:0";
    options.model_root = root_;
    options.log_requests = false;
    options.torch_threads = 1;
    auto server = PoseTransferServer::Start(options);
    ASSERT_TRUE(server.ok()) << server.status();
    if (i % 2) std::this_thread::sleep_for(std::chrono::milliseconds(i));
  }
}

TEST_F(ServerTest, StartFailsCleanlyWhenThePortIsTaken) {
  Start();
  ServerOptions options;
  options.address = absl::StrCat("127.0.0.1:", server_->port());
  options.model_root = root_;
  options.log_requests = false;
  const auto second = PoseTransferServer::Start(options);
  EXPECT_EQ(second.status().code(), absl::StatusCode::kUnavailable);
  ServerOptions bad;
  bad.worker_threads = 0;
  EXPECT_EQ(PoseTransferServer::Start(bad).status().code(), absl::StatusCode::kInvalidArgument);
  // A runner option out of range is refused before the server starts, naming the option.
  auto expect_refused = [&](void (*change)(ServerOptions&), const std::string& option) {
    ServerOptions changed = options;
    changed.address = "127.0.0.1:0";
    change(changed);
    const auto refused = PoseTransferServer::Start(changed);
    EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument) << option;
    EXPECT_THAT(std::string(refused.status().message()), HasSubstr(option));
  };
  expect_refused([](ServerOptions& o) { o.joint_placement_rounds = 9; }, "joint_placement_rounds");
  expect_refused([](ServerOptions& o) { o.keypoint_crop_rounds = 5; }, "keypoint_crop_rounds");
  expect_refused([](ServerOptions& o) { o.keypoint_readings = 0; }, "keypoint_readings");
  expect_refused([](ServerOptions& o) { o.keypoint_subsets = 5; }, "keypoint_subsets");
}

TEST_F(ServerTest, ListsModelsAndReportsHealth) {
  Start();
  v1::ListModelsResponse list;
  grpc::ClientContext context;
  ASSERT_TRUE(stub_->ListModels(&context, {}, &list).ok());
  ASSERT_EQ(list.models_size(), 1);
  EXPECT_EQ(list.models(0).name(), "humanoid");
  ASSERT_EQ(list.models(0).versions_size(), 1);
  EXPECT_EQ(list.models(0).versions(0).state(), v1::VersionStatus::AVAILABLE);
  EXPECT_EQ(list.models(0).versions(0).skeleton(), "humanoid-24");
  EXPECT_EQ(list.models(0).versions(0).joint_names_size(), 24);

  auto health = grpc::health::v1::Health::NewStub(channel_);
  for (const std::string service : {"", "humanoid", "posetransfer.v1.PoseTransfer"}) {
    grpc::health::v1::HealthCheckRequest request;
    request.set_service(service);
    grpc::health::v1::HealthCheckResponse response;
    grpc::ClientContext health_context;
    ASSERT_TRUE(health->Check(&health_context, request, &response).ok()) << service;
    EXPECT_EQ(response.status(), grpc::health::v1::HealthCheckResponse::SERVING) << service;
  }
  grpc::health::v1::HealthCheckRequest unknown;
  unknown.set_service("dragon");
  grpc::health::v1::HealthCheckResponse response;
  grpc::ClientContext unknown_context;
  EXPECT_EQ(health->Check(&unknown_context, unknown, &response).error_code(), grpc::NOT_FOUND);
}

TEST_F(ServerTest, ExportsPrometheusMetrics) {
  ServerOptions options;
  options.metrics_address = "127.0.0.1:0";
  Start(options);
  v1::TransferResponse response;
  ASSERT_TRUE(Call(Request(Body(2), Body(2)), &response).ok());
  v1::TransferRequest bad = Request(Body(2), Body(2));
  bad.mutable_source()->set_draco("junk");
  (void)Call(bad, &response);
  httplib::Client http("127.0.0.1", server_->metrics_port());
  // The metrics of a call are recorded just after its answer is sent: scrape until both
  // calls are in (or give up after 10 s and let the expectations below say what is missing).
  std::string body;
  auto complete = [&] {
    return body.find("code=\"OK\"} 1\n") != std::string::npos &&
           body.find("code=\"INVALID_ARGUMENT\"} 1\n") != std::string::npos &&
           body.find("posetransfer_in_flight_requests 0\n") != std::string::npos;
  };
  for (int i = 0; i < 1000 && !complete(); ++i) {
    const auto result = http.Get("/metrics");
    ASSERT_TRUE(result);
    EXPECT_EQ(result->status, 200);
    body = result->body;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_THAT(body, HasSubstr("posetransfer_requests_total{rpc=\"Transfer\",code=\"OK\"} 1\n"));
  EXPECT_THAT(body, HasSubstr("posetransfer_requests_total{rpc=\"Transfer\",code=\"INVALID_ARGUMENT\"} 1\n"));
  EXPECT_THAT(body, HasSubstr("posetransfer_request_seconds_count{rpc=\"Transfer\"} 2\n"));
  EXPECT_THAT(body, HasSubstr("posetransfer_loaded_versions{model=\"humanoid\"} 1\n"));
  EXPECT_THAT(body, HasSubstr("posetransfer_model_reloads_total{model=\"humanoid\",result=\"success\"} 1\n"));
  EXPECT_THAT(body, HasSubstr("posetransfer_in_flight_requests 0\n"));
}

// While clients send requests without pause, 5 new versions, 1 corrupt and 1
// half-written one appear: no request fails, the newest good version serves at the end
// and the bad ones are reported.
TEST_F(ServerTest, HotReloadUnderLoadFailsNoRequest) {
  Start();
  std::atomic<bool> stop{false};
  std::atomic<int> ok{0}, failed{0};
  std::vector<std::thread> clients;
  const v1::TransferRequest request = Request(Body(2), Body(2));
  for (int c = 0; c < 2; ++c) {
    clients.emplace_back([&] {
      while (!stop) {
        v1::TransferResponse response;
        const grpc::Status s = Call(request, &response);
        (s.ok() ? ok : failed)++;
        if (!s.ok()) ADD_FAILURE() << s.error_message();
      }
    });
  }
  for (int v = 2; v <= 6; ++v) {
    ASSERT_EQ(*testing::PublishTinyModel(root_, "humanoid", v), v);
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
  }
  // Version 7: complete but its weights do not match the manifest's checksum.
  fs::copy(fs::path(root_) / "humanoid/6", fs::path(root_) / "humanoid/.tmp-7",
           fs::copy_options::recursive);
  {
    std::fstream f(fs::path(root_) / "humanoid/.tmp-7/model.pt",
                   std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(200);
    f.write("corrupt!", 8);
  }
  fs::rename(fs::path(root_) / "humanoid/.tmp-7", fs::path(root_) / "humanoid/7");
  // Version 8: written in place by hand and never finished (no manifest).
  fs::create_directories(fs::path(root_) / "humanoid/8");
  fs::copy_file(fs::path(root_) / "humanoid/6/model.pt", fs::path(root_) / "humanoid/8/model.pt");
  ASSERT_TRUE(server_->models().WaitForIdle(absl::Seconds(60)));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  // On a busy machine the clients may not have finished many calls yet: give them up to
  // 30 s more (the count, not the time, is what is checked).
  for (int i = 0; i < 3000 && ok.load() <= 10; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  stop = true;
  for (std::thread& t : clients) t.join();
  EXPECT_EQ(failed.load(), 0);
  EXPECT_GT(ok.load(), 10);
  v1::TransferResponse response;
  ASSERT_TRUE(Call(request, &response).ok());
  EXPECT_EQ(response.model().version(), 6);
  const auto state = server_->models().StateOf("humanoid");
  ASSERT_TRUE(state.ok());
  std::map<int64_t, VersionState> by_version;
  for (const VersionState& v : state->versions) by_version[v.version] = v;
  EXPECT_EQ(by_version[6].state, VersionState::State::kAvailable);
  EXPECT_EQ(by_version[7].state, VersionState::State::kFailed);
  EXPECT_THAT(by_version[7].reason, HasSubstr("checksum"));
  EXPECT_EQ(by_version[8].state, VersionState::State::kFailed);
  EXPECT_THAT(by_version[8].reason, HasSubstr("manifest"));
  EXPECT_EQ(by_version[1].state, VersionState::State::kUnloaded);
  EXPECT_EQ(server_->metrics().Value("posetransfer_loaded_versions", {{"model", "humanoid"}}), 1);
  EXPECT_EQ(server_->metrics().Value("posetransfer_model_reloads_total",
                                     {{"model", "humanoid"}, {"result", "failure"}}),
            2);
}

TEST_F(ServerTest, ShutdownDrainsInFlightCallsAndRefusesNewOnes) {
  ServerOptions options;
  options.worker_threads = 1;
  Start(options);
  grpc::Status motion_status;
  int frames = 0;
  // Long enough (seconds) that the drain is still waiting for it below.
  std::thread motion = StartLongMotion(200, &motion_status, &frames);
  auto health = grpc::health::v1::Health::NewStub(channel_);
  std::atomic<bool> drained{false};
  std::thread stopper([&] { drained = server_->Shutdown(absl::Seconds(60)); });
  // Health turns NOT_SERVING first; from then on new calls are refused.
  grpc::health::v1::HealthCheckResponse state;
  for (int i = 0; i < 1000; ++i) {
    grpc::ClientContext context;
    grpc::health::v1::HealthCheckRequest request;
    if (health->Check(&context, request, &state).ok() &&
        state.status() == grpc::health::v1::HealthCheckResponse::NOT_SERVING) {
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_EQ(state.status(), grpc::health::v1::HealthCheckResponse::NOT_SERVING);
  v1::TransferResponse response;
  const grpc::Status refused = Call(Request(Body(1), Body(1)), &response);
  EXPECT_EQ(refused.error_code(), grpc::UNAVAILABLE) << refused.error_message();
  motion.join();
  stopper.join();
  EXPECT_TRUE(motion_status.ok()) << motion_status.error_message();
  EXPECT_EQ(frames, 200);
  EXPECT_TRUE(drained.load());
}

}  // namespace
}  // namespace posetransfer::server
