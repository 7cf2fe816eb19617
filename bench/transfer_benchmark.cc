// Per-request cost of the shipped humanoid model on this machine: one transfer of two
// ~7k-vertex meshes through PoseTransferRunner, and its parts (a cached source skips its
// analysis; a sphere, whose facing is ambiguous, gets the 8-turn facing ensemble and the
// vote check of its facing, and as a target the overlay check of its facing; the sampling
// of a mesh's surface).
//   build/bin/transfer_benchmark [--benchmark_filter=...]
// Reads the newest version of models/humanoid (or the version directory in the
// POSETRANSFER_MODEL environment variable) and samples/ relative to the project root
// (compiled in).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "pipeline/codec/mesh_file.h"
#include "pipeline/geometry/surface_samples.h"
#include "pipeline/geometry/vertex_normals.h"
#include "pipeline/inference/pose_transfer_runner.h"
#include "pipeline/model/model_repository.h"
#include "tests/testing/test_meshes.h"

namespace posetransfer::pipeline {
namespace {

struct Fixture {
  std::unique_ptr<PoseTransferRunner> runner;
  Mesh source, target, sphere;
};

const Fixture* Load() {
  static const Fixture* fixture = [] {
    auto f = new Fixture;
    const std::string root = POSETRANSFER_SOURCE_DIR;
    std::string model;
    if (const char* given = std::getenv("POSETRANSFER_MODEL")) {
      model = given;
    } else {
      model = absl::StrCat(root, "/models/humanoid/", HighestModelVersion(root + "/models", "humanoid"));
    }
    // POSETRANSFER_MIRROR_KEYPOINTS=1: RunnerOptions::mirror_keypoints;
    // POSETRANSFER_KEYPOINT_READINGS=N: RunnerOptions::keypoint_readings;
    // POSETRANSFER_KEYPOINT_SUBSETS=N: RunnerOptions::keypoint_subsets;
    // POSETRANSFER_JOINT_PLACEMENT_ROUNDS=N: RunnerOptions::joint_placement_rounds;
    // POSETRANSFER_KEYPOINT_CROP_ROUNDS=N: RunnerOptions::keypoint_crop_rounds;
    // POSETRANSFER_FACING_VOTE_CHECK=0: RunnerOptions::facing_vote_check off;
    // POSETRANSFER_SKELETON_TWIST=0: RunnerOptions::skeleton_twist off;
    // POSETRANSFER_FACING_OVERLAY_CHECK=0: RunnerOptions::facing_overlay_check off;
    // POSETRANSFER_BONE_SIDE_CHECK=0: RunnerOptions::bone_side_check off;
    // POSETRANSFER_FIT_STEPS=N: RunnerOptions::fit_steps (the default transfers' surface fit).
    const bool mirror = std::getenv("POSETRANSFER_MIRROR_KEYPOINTS") != nullptr;
    const char* readings_text = std::getenv("POSETRANSFER_KEYPOINT_READINGS");
    const int readings = readings_text != nullptr ? std::atoi(readings_text) : 1;
    const char* subsets_text = std::getenv("POSETRANSFER_KEYPOINT_SUBSETS");
    const int subsets = subsets_text != nullptr ? std::atoi(subsets_text) : -1;
    const char* rounds_text = std::getenv("POSETRANSFER_JOINT_PLACEMENT_ROUNDS");
    const int rounds = rounds_text != nullptr ? std::atoi(rounds_text) : -1;
    const char* crop_text = std::getenv("POSETRANSFER_KEYPOINT_CROP_ROUNDS");
    const int crop_rounds = crop_text != nullptr ? std::atoi(crop_text) : -1;
    const char* vote_text = std::getenv("POSETRANSFER_FACING_VOTE_CHECK");
    const bool vote = vote_text == nullptr || std::string(vote_text) != "0";
    const char* twist_text = std::getenv("POSETRANSFER_SKELETON_TWIST");
    const bool twist = twist_text == nullptr || std::string(twist_text) != "0";
    const char* overlay_text = std::getenv("POSETRANSFER_FACING_OVERLAY_CHECK");
    const bool overlay = overlay_text == nullptr || std::string(overlay_text) != "0";
    const char* side_text = std::getenv("POSETRANSFER_BONE_SIDE_CHECK");
    const bool side = side_text == nullptr || std::string(side_text) != "0";
    const char* fit_text = std::getenv("POSETRANSFER_FIT_STEPS");
    const int fit_steps = fit_text != nullptr ? std::atoi(fit_text) : -1;
    std::fprintf(stderr,
                 "transfer_benchmark: %s%s, keypoint readings %d, subsets %d, joint placement "
                 "rounds %d, crop rounds %d, fit steps %d (-1: default)%s%s%s%s\n",
                 model.c_str(), mirror ? ", mirror_keypoints" : "", readings, subsets, rounds,
                 crop_rounds, fit_steps,
                 vote ? "" : ", no facing vote check", twist ? "" : ", no skeleton twist",
                 overlay ? "" : ", no facing overlay check", side ? "" : ", no bone-side check");
    auto runner = PoseTransferRunner::Load(model, {.threads = 2,
                                                   .mirror_keypoints = mirror,
                                                   .keypoint_readings = readings,
                                                   .keypoint_subsets = subsets,
                                                   .joint_placement_rounds = rounds,
                                                   .keypoint_crop_rounds = crop_rounds,
                                                   .facing_vote_check = vote,
                                                   .facing_overlay_check = overlay,
                                                   .skeleton_twist = twist,
                                                   .bone_side_check = side,
                                                   .fit_steps = fit_steps});
    // The 6,710-vertex sample as both source and target.
    auto s = ReadMeshFile(root + "/samples/humanoid_tgt.obj");
    auto t = ReadMeshFile(root + "/samples/humanoid_tgt.obj");
    if (!runner.ok() || !s.ok() || !t.ok()) {
      std::fprintf(stderr, "transfer_benchmark: cannot load the model or the samples\n");
      std::exit(1);
    }
    f->runner = *std::move(runner);
    f->source = s->mesh;
    f->target = t->mesh;
    f->sphere = testing::Icosphere(5);  // 10,242 vertices
    (void)f->runner->Transfer(f->source, f->target, {});  // LibTorch's first-call set-up
    return f;
  }();
  return fixture;
}

void BM_TransferTwoMeshes(benchmark::State& state) {
  const Fixture* f = Load();
  for (auto _ : state) {
    auto r = f->runner->Transfer(f->source, f->target, {});
    benchmark::DoNotOptimize(r);
  }
  state.counters["vertices"] = static_cast<double>(f->source.num_vertices() + f->target.num_vertices());
}
BENCHMARK(BM_TransferTwoMeshes)->Unit(benchmark::kMillisecond)->UseRealTime();

// One mesh as a source (keypoints, twists, per-point encoding, skinning weights) or as
// a target (keypoints and twists only).
void BM_AnalyzeOneMesh(benchmark::State& state, AnalysisRole role) {
  const Fixture* f = Load();
  for (auto _ : state) {
    auto a = f->runner->Analyze(f->target, {}, role);
    benchmark::DoNotOptimize(a);
  }
}
BENCHMARK_CAPTURE(BM_AnalyzeOneMesh, source, AnalysisRole::kSource)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_AnalyzeOneMesh, target, AnalysisRole::kTarget)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_AnalyzeAmbiguousTarget(benchmark::State& state) {
  const Fixture* f = Load();
  for (auto _ : state) {
    auto a = f->runner->Analyze(f->sphere, {}, AnalysisRole::kTarget);
    benchmark::DoNotOptimize(a);
  }
}
BENCHMARK(BM_AnalyzeAmbiguousTarget)->Unit(benchmark::kMillisecond)->UseRealTime();

// A cached source onto a cached sphere: the overlay check reads the sphere turned round
// as well and poses the source both ways (BM_TransferCachedSource/fit_steps:0 without it).
void BM_TransferToAmbiguousTarget(benchmark::State& state) {
  const Fixture* f = Load();
  auto s = f->runner->Analyze(f->source, {});
  auto t = f->runner->Analyze(f->sphere, {}, AnalysisRole::kTarget);
  for (auto _ : state) {
    auto r = f->runner->Transfer(*s->analysis, *t->analysis, {});
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_TransferToAmbiguousTarget)->Unit(benchmark::kMillisecond)->UseRealTime();

// Argument: TransferOptions::fit_steps (0: no surface fit; 1 is the default).
void BM_TransferCachedSource(benchmark::State& state) {
  const Fixture* f = Load();
  auto s = f->runner->Analyze(f->source, {});
  auto t = f->runner->Analyze(f->target, {}, AnalysisRole::kTarget);
  const TransferOptions options{.fit_steps = static_cast<int>(state.range(0))};
  for (auto _ : state) {
    auto r = f->runner->Transfer(*s->analysis, *t->analysis, options);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_TransferCachedSource)
    ->ArgName("fit_steps")
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->Arg(30)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The sampling of the 6,710-vertex sample's surface a transfer makes per mesh: the
// triangles' order (OrderSurface), then the points of each sampling from it (argument:
// how many; 1,024 for the detector, kCropSamples for the crop refiner).
void BM_OrderSurface(benchmark::State& state) {
  const Fixture* f = Load();
  for (auto _ : state) {
    SurfaceOrder order = OrderSurface(f->target.V, f->target.F);
    benchmark::DoNotOptimize(order);
  }
}
BENCHMARK(BM_OrderSurface)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SurfaceSamplesFromOrder(benchmark::State& state) {
  const Fixture* f = Load();
  const SurfaceOrder order = OrderSurface(f->target.V, f->target.F);
  for (auto _ : state) {
    Vertices samples = SurfaceSamples(f->target.V, f->target.F, order, state.range(0));
    benchmark::DoNotOptimize(samples);
  }
}
BENCHMARK(BM_SurfaceSamplesFromOrder)->Arg(1024)->Arg(4096)->Unit(benchmark::kMillisecond)->UseRealTime();

// The outward normals the bone-side check reads of a source (here the 6,710-vertex sample).
void BM_OutwardVertexNormals(benchmark::State& state) {
  const Fixture* f = Load();
  for (auto _ : state) {
    Vertices normals = OutwardVertexNormals(f->target.V, f->target.F);
    benchmark::DoNotOptimize(normals);
  }
}
BENCHMARK(BM_OutwardVertexNormals)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace posetransfer::pipeline

BENCHMARK_MAIN();
