// The small parts of the server: analysis cache, metrics text, work queue, repository scan.
#include <filesystem>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "absl/synchronization/notification.h"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"
#include "server/analysis_cache.h"
#include "server/metrics.h"
#include "server/model_manager.h"
#include "server/model_source.h"
#include "server/status_conversion.h"
#include "server/work_queue.h"

namespace posetransfer::server {
namespace {

using ::testing::HasSubstr;

std::shared_ptr<const pipeline::AnalysisResult> Analysis(int rows) {
  auto a = std::make_shared<pipeline::AnalysisResult>();
  a->weights.resize(rows, 1);
  return a;
}

TEST(AnalysisCache, EvictsLeastRecentlyUsed) {
  AnalysisCache cache(2);
  cache.Insert("a", Analysis(1));
  cache.Insert("b", Analysis(2));
  ASSERT_NE(cache.Find("a"), nullptr);  // a is now the most recent
  cache.Insert("c", Analysis(3));
  EXPECT_EQ(cache.size(), 2u);
  EXPECT_EQ(cache.Find("b"), nullptr);
  EXPECT_EQ(cache.Find("a")->weights.rows(), 1);
  EXPECT_EQ(cache.Find("c")->weights.rows(), 3);
}

TEST(AnalysisCache, KeyDependsOnContentModelAndAxis) {
  const std::string k = AnalysisCache::Key("m", 1, 0, 0, "bytes");
  EXPECT_EQ(k, AnalysisCache::Key("m", 1, 0, 0, "bytes"));
  EXPECT_NE(k, AnalysisCache::Key("m", 2, 0, 0, "bytes"));
  EXPECT_NE(k, AnalysisCache::Key("m", 1, 0, 2, "bytes"));
  EXPECT_NE(k, AnalysisCache::Key("m", 1, 2, 0, "bytes"));
  EXPECT_NE(k, AnalysisCache::Key("m", 1, 0, 0, "bytez"));
  const std::string rigged = AnalysisCache::Key("m", 1, 0, 0, "bytes", "rig");
  EXPECT_NE(k, rigged);
  EXPECT_EQ(rigged, AnalysisCache::Key("m", 1, 0, 0, "bytes", "rig"));
  EXPECT_NE(rigged, AnalysisCache::Key("m", 1, 0, 0, "bytes", "rig2"));
  AnalysisCache off(0);
  off.Insert(k, Analysis(1));
  EXPECT_EQ(off.Find(k), nullptr);
}

TEST(MetricsRegistry, RendersCountersGaugesAndCumulativeHistograms) {
  MetricsRegistry r;
  r.Describe("requests_total", MetricsRegistry::Type::kCounter, "Requests.");
  r.Describe("latency_seconds", MetricsRegistry::Type::kHistogram, "Latency.", {0.1, 1});
  r.Increment("requests_total", {{"rpc", "Transfer"}, {"code", "OK"}});
  r.Increment("requests_total", {{"rpc", "Transfer"}, {"code", "OK"}}, 2);
  r.Observe("latency_seconds", {{"rpc", "Transfer"}}, 0.05);
  r.Observe("latency_seconds", {{"rpc", "Transfer"}}, 0.5);
  r.Observe("latency_seconds", {{"rpc", "Transfer"}}, 5);
  EXPECT_EQ(r.Value("requests_total", {{"rpc", "Transfer"}, {"code", "OK"}}), 3);
  const std::string text = r.Render();
  EXPECT_THAT(text, HasSubstr("# TYPE requests_total counter\n"));
  EXPECT_THAT(text, HasSubstr("requests_total{rpc=\"Transfer\",code=\"OK\"} 3\n"));
  EXPECT_THAT(text, HasSubstr("latency_seconds_bucket{rpc=\"Transfer\",le=\"0.10000000000000001\"} 1\n"));
  EXPECT_THAT(text, HasSubstr("latency_seconds_bucket{rpc=\"Transfer\",le=\"1\"} 2\n"));
  EXPECT_THAT(text, HasSubstr("latency_seconds_bucket{rpc=\"Transfer\",le=\"+Inf\"} 3\n"));
  EXPECT_THAT(text, HasSubstr("latency_seconds_count{rpc=\"Transfer\"} 3\n"));
}

TEST(WorkQueue, RefusesWorkBeyondWorkersPlusDepth) {
  WorkQueue queue(/*threads=*/1, /*depth=*/1);
  absl::Notification started, release;
  ASSERT_TRUE(queue.TrySubmit([&] {
    started.Notify();
    release.WaitForNotification();
  }));
  started.WaitForNotification();
  std::atomic<int> ran{0};
  EXPECT_TRUE(queue.TrySubmit([&] { ++ran; }));   // waits in the queue
  EXPECT_FALSE(queue.TrySubmit([&] { ++ran; }));  // full
  EXPECT_EQ(queue.pending(), 2);
  release.Notify();
  while (queue.pending() > 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  EXPECT_EQ(ran.load(), 1);
}

TEST(ScanModelRoot, ListsNumberedVersionsAndSkipsTemporaryFolders) {
  namespace fs = std::filesystem;
  const fs::path root = fs::temp_directory_path() / ("pt_scan_" + std::to_string(::getpid()));
  fs::remove_all(root);
  for (const char* d : {"a/1", "a/10", "a/2", "a/.tmp-3-1", "a/x", "a/-4", ".hidden/1", "b"}) {
    fs::create_directories(root / d);
  }
  std::ofstream(root / "a/2/manifest.json") << "{}";
  const auto models = ScanModelRoot(root.string());
  ASSERT_EQ(models.size(), 2u);
  const auto& a = models.at("a");
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(a[0].version, 1);
  EXPECT_EQ(a[1].version, 2);
  EXPECT_EQ(a[2].version, 10);
  EXPECT_TRUE(a[0].fingerprint.empty());
  EXPECT_FALSE(a[1].fingerprint.empty());
  EXPECT_TRUE(models.at("b").empty());
  EXPECT_TRUE(ScanModelRoot((root / "missing").string()).empty());
  fs::remove_all(root);
}

// Models load one at a time; while the first loads, a request for the second, already on
// disk, is told to retry (Unavailable), and one for a model not on disk is NotFound.
TEST(ModelManager, ModelsOnDiskAreKnownBeforeTheirTurnToLoad) {
  namespace fs = std::filesystem;
  const fs::path root = fs::temp_directory_path() / ("pt_manager_" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root / "a/1");
  fs::create_directories(root / "b/1");
  absl::Notification loading, release;
  ModelManagerOptions options;
  options.root = root.string();
  options.loader = [&](const std::string& directory)
      -> absl::StatusOr<std::shared_ptr<const pipeline::PoseTransferRunner>> {
    if (directory.find("/a/") != std::string::npos && !loading.HasBeenNotified()) {
      loading.Notify();
      release.WaitForNotification();
    }
    return absl::DataLossError("not a model");
  };
  absl::StatusOr<std::unique_ptr<ModelManager>> manager = ModelManager::Create(options);
  ASSERT_TRUE(manager.ok()) << manager.status();
  loading.WaitForNotification();
  const absl::StatusOr<ServableHandle> b = (*manager)->Get("b", 0);
  EXPECT_EQ(b.status().code(), absl::StatusCode::kUnavailable) << b.status();
  EXPECT_THAT(b.status().message(), HasSubstr("not serving"));
  EXPECT_EQ((*manager)->Get("c", 0).status().code(), absl::StatusCode::kNotFound);
  release.Notify();
  EXPECT_TRUE((*manager)->WaitForIdle(absl::Seconds(30)));
  const absl::StatusOr<ServableHandle> failed = (*manager)->Get("b", 0);
  EXPECT_THAT(failed.status().message(), HasSubstr("failed to load"));
  manager->reset();
  fs::remove_all(root);
}

// Messages that quote client bytes (a Draco attribute's name) still reach the client
// as UTF-8 with parseable details; well-formed UTF-8 passes unchanged. (Found by
// request_fuzz: a binary attribute name made the details unparseable.)
TEST(StatusConversion, MessagesBecomeValidUtf8AndDetailsParse) {
  EXPECT_EQ(ValidUtf8("plain"), "plain");
  EXPECT_EQ(ValidUtf8("caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80"), "caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80");
  EXPECT_EQ(ValidUtf8(std::string("a\xff" "b\xc3", 4)), "a\\xffb\\xc3");
  EXPECT_EQ(ValidUtf8("\xc0\xaf"), "\\xc0\\xaf");          // overlong '/'
  EXPECT_EQ(ValidUtf8("\xed\xa0\x80"), "\\xed\\xa0\\x80");  // a surrogate
  const absl::Status s = WithField(
      absl::InvalidArgumentError(std::string("Draco attribute 'p\xfe\x01' has non-finite values")),
      "target.draco");
  const grpc::Status g = ToGrpcStatus(s);
  EXPECT_EQ(g.error_message(), "target.draco: Draco attribute 'p\\xfe\x01' has non-finite values");
  google::rpc::Status details;
  google::rpc::BadRequest bad;
  ASSERT_TRUE(details.ParseFromString(g.error_details()));
  ASSERT_TRUE(details.details(0).UnpackTo(&bad));
  EXPECT_EQ(bad.field_violations(0).field(), "target.draco");
}

}  // namespace
}  // namespace posetransfer::server
