// A bounded soak of the server on loopback: several clients send a mix of valid
// transfers, analyses and motions, invalid uploads, calls that are cancelled or run out
// of time, while new model versions keep being published (and old ones removed). No
// valid call may fail, the server must stay up, and its memory must stay flat.
// POSETRANSFER_SOAK_SECONDS sets the length (default 60). The RSS curve is printed.
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"
#include "pipeline/codec/draco_codec.h"
#include "posetransfer/v1/posetransfer.grpc.pb.h"
#include "server/pose_transfer_server.h"
#include "tests/testing/temp_paths.h"
#include "tests/testing/test_meshes.h"
#include "tests/testing/test_models.h"

namespace posetransfer::server {
namespace {

namespace fs = std::filesystem;

// Resident set size of this process (the in-process server and its clients), in MB.
double RssMb() {
  std::ifstream status("/proc/self/status");
  std::string key;
  while (status >> key) {
    if (key == "VmRSS:") {
      double kb = 0;
      status >> kb;
      return kb / 1024;
    }
  }
  return 0;
}

v1::Mesh Upload(const pipeline::Mesh& m) {
  v1::Mesh out;
  out.set_draco(*pipeline::EncodeDraco(m, {}));
  return out;
}

pipeline::Mesh Body(int subdivisions, float stretch) {
  pipeline::Mesh m = testing::Icosphere(subdivisions);
  m.V.col(1) *= stretch;
  return m;
}

struct Counts {
  std::atomic<int> valid{0}, valid_failed{0}, invalid{0}, invalid_accepted{0}, cancelled{0};
};

TEST(ServerSoak, MixedTrafficWithReloadsFailsNoValidCallAndKeepsMemoryFlat) {
  const char* env = std::getenv("POSETRANSFER_SOAK_SECONDS");
  const int seconds = env ? std::max(10, std::atoi(env)) : 60;
  const std::string root = testing::ProcessTempPath("soak");
  fs::remove_all(root);
  ASSERT_TRUE(testing::PublishTinyModel(root, "humanoid").ok());

  ServerOptions options;
  options.address = "127.0.0.1:0";
  options.model_root = root;
  options.poll_interval = absl::Milliseconds(200);
  options.log_requests = false;
  options.torch_threads = 1;
  options.worker_threads = 2;
  options.queue_depth = 64;
  options.analysis_cache_entries = 8;  // full within seconds, so growth after that is not the cache
  auto server = PoseTransferServer::Start(options);
  ASSERT_TRUE(server.ok()) << server.status();
  ASSERT_TRUE((*server)->models().WaitForIdle(absl::Seconds(60)));
  auto channel = grpc::CreateChannel(absl::StrCat("127.0.0.1:", (*server)->port()),
                                     grpc::InsecureChannelCredentials());

  const std::vector<v1::Mesh> meshes = {Upload(Body(2, 3)), Upload(Body(2, 2.5f)), Upload(Body(3, 3))};
  v1::Mesh garbage;
  garbage.set_draco("DRACO\x02\x02\x01\x01garbage");
  const v1::Mesh heavy = Upload(Body(5, 3));  // 10,242 vertices: slow enough to cancel
  v1::Mesh bad_axis = meshes[0];
  bad_axis.set_up_axis(static_cast<v1::UpAxis>(42));

  std::atomic<bool> stop{false};
  Counts counts;
  auto client = [&](uint32_t seed) {
    auto stub = v1::PoseTransfer::NewStub(channel);
    std::mt19937 rng(seed);
    while (!stop) {
      grpc::ClientContext context;
      context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
      const int kind = static_cast<int>(rng() % 10);
      const v1::Mesh& a = meshes[rng() % meshes.size()];
      const v1::Mesh& b = meshes[rng() % meshes.size()];
      if (kind < 4) {  // valid transfer
        v1::TransferRequest request;
        *request.mutable_source() = a;
        *request.mutable_target() = b;
        v1::TransferResponse response;
        const grpc::Status s = stub->Transfer(&context, request, &response);
        ++counts.valid;
        if (!s.ok() || response.deformed_draco().empty()) {
          ++counts.valid_failed;
          ADD_FAILURE() << "valid transfer failed: " << s.error_code() << " " << s.error_message();
        }
      } else if (kind == 4) {  // valid analyse
        v1::AnalyzeRequest request;
        *request.mutable_mesh() = a;
        v1::AnalyzeResponse response;
        const grpc::Status s = stub->Analyze(&context, request, &response);
        ++counts.valid;
        if (!s.ok()) {
          ++counts.valid_failed;
          ADD_FAILURE() << "valid analyze failed: " << s.error_message();
        }
      } else if (kind == 5) {  // valid motion of 3 frames
        v1::TransferMotionRequest request;
        *request.mutable_source() = a;
        for (int i = 0; i < 3; ++i) *request.add_targets() = meshes[i];
        auto reader = stub->TransferMotion(&context, request);
        v1::TransferMotionFrame frame;
        int frames = 0;
        while (reader->Read(&frame)) ++frames;
        const grpc::Status s = reader->Finish();
        ++counts.valid;
        if (!s.ok() || frames != 3) {
          ++counts.valid_failed;
          ADD_FAILURE() << "valid motion failed: " << s.error_message() << " after " << frames;
        }
      } else if (kind <= 7) {  // invalid uploads
        v1::TransferRequest request;
        *request.mutable_source() = kind == 6 ? garbage : bad_axis;
        *request.mutable_target() = b;
        v1::TransferResponse response;
        const grpc::Status s = stub->Transfer(&context, request, &response);
        ++counts.invalid;
        if (s.error_code() != grpc::INVALID_ARGUMENT) {
          ++counts.invalid_accepted;
          ADD_FAILURE() << "invalid upload answered " << s.error_code();
        }
      } else {  // cancelled or out of time
        grpc::ClientContext short_context;
        short_context.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(rng() % 20));
        v1::TransferMotionRequest request;
        *request.mutable_source() = heavy;
        for (int i = 0; i < 8; ++i) *request.add_targets() = meshes[2];
        auto reader = stub->TransferMotion(&short_context, request);
        v1::TransferMotionFrame frame;
        if (kind == 9 && reader->Read(&frame)) short_context.TryCancel();
        while (reader->Read(&frame)) {
        }
        reader->Finish();
        ++counts.cancelled;
      }
    }
  };
  // Publishes a new version every 2 s and removes versions two behind.
  auto publisher = [&] {
    int64_t latest = 1;
    while (!stop) {
      std::this_thread::sleep_for(std::chrono::seconds(2));
      absl::StatusOr<int64_t> v = testing::PublishTinyModel(root, "humanoid", static_cast<uint64_t>(latest + 1));
      ASSERT_TRUE(v.ok()) << v.status();
      latest = *v;
      if (latest > 3) fs::remove_all(fs::path(root) / "humanoid" / std::to_string(latest - 3));
    }
  };

  std::vector<std::thread> threads;
  for (uint32_t c = 0; c < 3; ++c) threads.emplace_back(client, 100 + c);
  threads.emplace_back(publisher);
  std::vector<std::pair<int, double>> curve;
  for (int t = 0; t <= seconds; t += 5) {
    curve.emplace_back(t, RssMb());
    if (t < seconds) std::this_thread::sleep_for(std::chrono::seconds(5));
  }
  stop = true;
  for (std::thread& t : threads) t.join();

  std::printf("soak: %d s, %d valid calls (%d failed), %d invalid (%d accepted), %d cancelled or timed out\n",
              seconds, counts.valid.load(), counts.valid_failed.load(), counts.invalid.load(),
              counts.invalid_accepted.load(), counts.cancelled.load());
  std::printf("soak: RSS MB by second:");
  for (const auto& [t, mb] : curve) std::printf(" %d:%.0f", t, mb);
  std::printf("\n");
  EXPECT_GT(counts.valid.load(), 50);
  EXPECT_EQ(counts.valid_failed.load(), 0);
  EXPECT_EQ(counts.invalid_accepted.load(), 0);
  // Flat: after the first third (caches, allocator arenas, loaded versions warm up),
  // memory may not keep growing.
  const double warm = curve[curve.size() / 3].second, last = curve.back().second;
  EXPECT_LT(last, warm * 1.15 + 40) << "RSS grew from " << warm << " MB to " << last << " MB";
  server->reset();
  fs::remove_all(root);
}

}  // namespace
}  // namespace posetransfer::server
