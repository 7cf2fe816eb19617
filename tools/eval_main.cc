// posetransfer-eval: scores a transfer method on the procedural test pair lists, or
// scores the outputs another system wrote for a folder of triplets.
//
//   posetransfer-eval --data data/synth --method oracle|source|oracle-no-twist|model
//                     [--model models/humanoid/1] [--lists humanoid,quadruped,...]
//                     [--json out.json] [--preview DIR] [--preview_count 4]
//                     [--labelled_keypoints source|target|both] [--labelled_weights]
//                     [--forward +z]
//   posetransfer-eval --triplets DIR   (NN_src.obj, NN_tgt.obj, NN_gt.obj, NN_out.obj;
//                                       without NN_out the source itself is scored)
//   posetransfer-eval --triplets DIR --model M [--variant lowpoly|headless]
//                     [--triplet_out DIR] [--forward +x]
// Exit codes: 0 ok, 2 usage, 3 unreadable input, 4 output not written.
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <ATen/Parallel.h>
#include <nlohmann/json.hpp>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/flags/usage.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "pipeline/codec/mesh_file.h"
#include "pipeline/common/file_io.h"
#include "pipeline/common/status_macros.h"
#include "pipeline/eval/evaluate.h"
#include "pipeline/eval/triplet_variants.h"
#include "pipeline/geometry/pose_metrics.h"
#include "pipeline/inference/pose_transfer_runner.h"
#include "pipeline/render/rasterizer.h"

ABSL_FLAG(std::string, data, "", "Data set root written by posetransfer-synth.");
ABSL_FLAG(std::string, method, "source", "source, oracle, oracle-no-twist or model.");
ABSL_FLAG(std::string, model, "", "Model version directory for --method model (and --triplets).");
ABSL_FLAG(std::string, triplet_out, "", "With --triplets and --model: write NN_out.obj here.");
ABSL_FLAG(std::string, lists, "humanoid,quadruped,cross_resolution", "Pair lists to score.");
ABSL_FLAG(std::string, json, "", "Also write the report as JSON here.");
ABSL_FLAG(std::string, preview, "", "Folder for source | target | result | truth PNGs.");
ABSL_FLAG(int, preview_count, 4, "Pairs per list to preview.");
ABSL_FLAG(std::string, triplets, "", "Score a folder of NN_src/NN_gt/NN_out OBJ triplets.");
ABSL_FLAG(std::string, labelled_keypoints, "",
          "With --method model: source, target or both: give the model those meshes' "
          "labelled keypoints instead of detecting them (what the detector's errors cost).");
ABSL_FLAG(bool, labelled_weights, false,
          "With --method model: give the model the source's true skinning weights instead "
          "of the skinning network's (what the skinning's errors cost).");
ABSL_FLAG(std::string, variant, "",
          "With --triplets: score a harder version of each triplet (the model's transfer, or "
          "without --model the source itself): lowpoly "
          "(every mesh merged on a 24-cell grid) or headless (every character without its "
          "head).");
ABSL_FLAG(bool, mirror_keypoints, false,
          "The detector also reads each mesh's mirror image and averages both answers "
          "(more accurate; a second detector pass per mesh).");
ABSL_FLAG(int32_t, keypoint_readings, 1,
          "With --model: sets of surface samples the detector reads of each mesh, its "
          "answers averaged (RunnerOptions::keypoint_readings; a detector pass per set).");
ABSL_FLAG(int32_t, keypoint_subsets, -1,
          "With --model: interleaved subsets the detector reads each set as, its answers "
          "averaged (RunnerOptions::keypoint_subsets; -1: the model's default, 2 for humanoid "
          "models and 1 for others).");
ABSL_FLAG(int32_t, joint_placement_rounds, -1,
          "With --model: rounds of joint placement from skinning weights "
          "(RunnerOptions::joint_placement_rounds; 0: none, -1: the default).");
ABSL_FLAG(int32_t, keypoint_crop_rounds, -1,
          "With --model: rounds of the crop refiner, for models that have one "
          "(RunnerOptions::keypoint_crop_rounds; 0: none, -1: the default).");
ABSL_FLAG(bool, facing_vote_check, true,
          "With --model: turn an estimated facing round where the detector's votes say so "
          "(RunnerOptions::facing_vote_check; --nofacing_vote_check: never).");
ABSL_FLAG(bool, facing_overlay_check, true,
          "With --model: read an ambiguous target turned round as well and keep the reading "
          "whose result overlays it closer (RunnerOptions::facing_overlay_check; "
          "--nofacing_overlay_check: never).");
ABSL_FLAG(bool, bone_side_check, true,
          "With --model: drop a source's skinning weights on bones that lie outside the "
          "surface around their vertex (RunnerOptions::bone_side_check; "
          "--nobone_side_check: the network's weights as they are).");
ABSL_FLAG(bool, skeleton_twist, true,
          "With --model: the twist of hips, shoulders and the chest from the skeleton where "
          "it shows it (RunnerOptions::skeleton_twist; --noskeleton_twist: the twist network "
          "alone).");
ABSL_FLAG(int32_t, fit_steps, -1,
          "With --method model: steps of the surface fit of each target's keypoints "
          "(TransferOptions::fit_steps; 0: none; -1: the default, 1 for humanoid models).");
ABSL_FLAG(std::string, forward, "",
          "With --method model: the axis every character faces (+z, ...); empty: estimated.");

namespace posetransfer::tools {
namespace {

using pipeline::Vertices;

std::string Optional(const std::optional<double>& v, const char* format) {
  return v ? absl::StrFormat(format, *v) : std::string("-");
}

void RenderPreview(const std::string& path, const pipeline::PairInputs& in,
                   const Vertices& result, const Vertices& truth) {
  constexpr int kTile = 240;
  pipeline::Image image(4 * kTile, kTile);
  const pipeline::Mesh meshes[] = {in.source.mesh, in.target.mesh,
                                   {result, in.source.mesh.F}, {truth, in.source.mesh.F}};
  const Eigen::Vector3f colors[] = {{0.55f, 0.65f, 0.85f}, {0.7f, 0.7f, 0.7f},
                                    {0.5f, 0.8f, 0.55f}, {0.85f, 0.7f, 0.45f}};
  for (int t = 0; t < 4; ++t) {
    pipeline::TileView view;
    view.x = t * kTile;
    view.width = view.height = kTile;
    view.color = colors[t];
    pipeline::RenderMesh(meshes[t], view, &image);
  }
  (void)pipeline::WritePng(image, path);
}

absl::StatusOr<std::unique_ptr<pipeline::PoseTransferRunner>> LoadRunner() {
  if (absl::GetFlag(FLAGS_model).empty()) {
    return absl::InvalidArgumentError("--model DIR (a model version directory) is needed");
  }
  return pipeline::PoseTransferRunner::Load(
      absl::GetFlag(FLAGS_model),
      {.mirror_keypoints = absl::GetFlag(FLAGS_mirror_keypoints),
       .keypoint_readings = absl::GetFlag(FLAGS_keypoint_readings),
       .keypoint_subsets = absl::GetFlag(FLAGS_keypoint_subsets),
       .joint_placement_rounds = absl::GetFlag(FLAGS_joint_placement_rounds),
       .keypoint_crop_rounds = absl::GetFlag(FLAGS_keypoint_crop_rounds),
       .facing_vote_check = absl::GetFlag(FLAGS_facing_vote_check),
       .facing_overlay_check = absl::GetFlag(FLAGS_facing_overlay_check),
       .skeleton_twist = absl::GetFlag(FLAGS_skeleton_twist),
       .bone_side_check = absl::GetFlag(FLAGS_bone_side_check)});
}

// What of the labels the model is given: which meshes' keypoints (--labelled_keypoints)
// and whether the source's weights (--labelled_weights).
struct Labelled {
  bool source = false, target = false, weights = false;
};

absl::StatusOr<Labelled> ParseLabelledKeypoints(const std::string& text) {
  if (text.empty()) return Labelled{};
  if (text == "source") return Labelled{true, false};
  if (text == "target") return Labelled{false, true};
  if (text == "both") return Labelled{true, true};
  return absl::InvalidArgumentError(
      absl::StrCat("--labelled_keypoints '", text, "': give source, target or both"));
}

// `orientation`: +Y up, and the facing of --forward when given.
pipeline::TransferMethod ModelMethod(const pipeline::PoseTransferRunner* runner,
                                     const pipeline::MeshOrientation& orientation,
                                     Labelled labelled) {
  return [runner, orientation, labelled](const pipeline::PairInputs& in)
             -> absl::StatusOr<pipeline::TransferOutput> {
    if (in.tree->name() != runner->tree()) {
      return absl::FailedPreconditionError(absl::StrCat(
          "the model is for ", runner->tree(), ", the pair is ", in.tree->name()));
    }
    absl::StatusOr<pipeline::AnalysisResult> s =
        runner->Analyze(in.source.mesh, orientation, pipeline::AnalysisRole::kSource,
                        labelled.source ? &in.source_labels.keypoints : nullptr,
                        labelled.weights ? &in.true_weights : nullptr);
    if (!s.ok()) return s.status();
    absl::StatusOr<pipeline::AnalysisResult> t =
        runner->Analyze(in.target.mesh, orientation, pipeline::AnalysisRole::kTarget,
                        labelled.target ? &in.target_labels.keypoints : nullptr);
    if (!t.ok()) return t.status();
    absl::StatusOr<pipeline::RunnerResult> r = runner->Transfer(
        *s->analysis, *t->analysis, {.fit_steps = absl::GetFlag(FLAGS_fit_steps)});
    if (!r.ok()) return r.status();
    return pipeline::TransferOutput{r->V, r->result_keypoints, r->weights, s->facing.forward,
                                    r->target_facing.forward};
  };
}

// The triplets NN_{src,tgt,gt}.obj of `dir` (NN = 00, 01, ...), and NN_out.obj as each
// one's output where `outputs` (else the output is empty).
absl::Status ReadTriplets(const std::string& dir, bool outputs,
                          std::vector<pipeline::Triplet>* triplets,
                          std::vector<std::optional<Vertices>>* written) {
  for (int i = 0;; ++i) {
    pipeline::Triplet t;
    t.id = absl::StrFormat("%02d", i);
    const std::string base = absl::StrCat(dir, "/", t.id);
    if (!std::filesystem::exists(base + "_src.obj")) break;
    for (auto [suffix, mesh] : {std::pair{"_src.obj", &t.source},
                                {"_tgt.obj", &t.target},
                                {"_gt.obj", &t.truth}}) {
      PT_ASSIGN_OR_RETURN(pipeline::AttributedMesh m, pipeline::ReadMeshFile(base + suffix));
      *mesh = std::move(m.mesh);
    }
    std::optional<Vertices> out;
    if (outputs && std::filesystem::exists(base + "_out.obj")) {
      PT_ASSIGN_OR_RETURN(pipeline::AttributedMesh m, pipeline::ReadMeshFile(base + "_out.obj"));
      out = std::move(m.mesh.V);
    }
    triplets->push_back(std::move(t));
    written->push_back(std::move(out));
  }
  if (triplets->empty()) return absl::NotFoundError(absl::StrCat("no NN_src.obj triplets in ", dir));
  return absl::OkStatus();
}

int ScoreTriplets(const std::string& dir, const pipeline::MeshOrientation& orientation) {
  absl::StatusOr<pipeline::TripletVariant> variant =
      pipeline::ParseTripletVariant(absl::GetFlag(FLAGS_variant));
  if (!variant.ok()) {
    std::fprintf(stderr, "--variant: %s\n", std::string(variant.status().message()).c_str());
    return 2;
  }
  std::unique_ptr<pipeline::PoseTransferRunner> runner;
  if (!absl::GetFlag(FLAGS_model).empty()) {
    auto loaded = LoadRunner();
    if (!loaded.ok()) {
      std::fprintf(stderr, "%s\n", loaded.status().ToString().c_str());
      return 3;
    }
    runner = std::move(*loaded);
  }
  std::vector<pipeline::Triplet> triplets;
  std::vector<std::optional<Vertices>> written;
  // Outputs another system wrote fit the triplets as they are, not a variant.
  absl::Status read = ReadTriplets(dir, runner == nullptr && *variant == pipeline::TripletVariant::kAsIs,
                                   &triplets, &written);
  if (read.ok()) read = pipeline::ApplyTripletVariant(*variant, triplets);
  if (!read.ok()) {
    std::fprintf(stderr, "%s\n", read.ToString().c_str());
    return 3;
  }
  const std::string write_dir = absl::GetFlag(FLAGS_triplet_out);
  if (!write_dir.empty()) std::filesystem::create_directories(write_dir);
  double pmd_sum = 0, cd_sum = 0;
  int outputs = 0;
  std::printf("%-4s %10s %10s  %s\n", "id", "PMD", "CD", "scored");
  for (size_t i = 0; i < triplets.size(); ++i) {
    const pipeline::Triplet& t = triplets[i];
    // Without a model or an NN_out.obj, the source itself is scored.
    Vertices scored = written[i].value_or(t.source.V);
    absl::Status status;
    if (runner != nullptr) {
      absl::StatusOr<pipeline::RunnerResult> result = runner->Transfer(
          t.source, t.target, {.fit_steps = absl::GetFlag(FLAGS_fit_steps)}, orientation);
      status = result.status();
      if (status.ok()) scored = result->V;
      if (status.ok() && !write_dir.empty()) {
        status = pipeline::WriteMeshFile(absl::StrCat(write_dir, "/", t.id, "_out.obj"),
                                         {{scored, t.source.F}, {}});
      }
    }
    absl::StatusOr<double> pmd = 0.0, cd = 0.0;
    if (status.ok()) {
      pmd = pipeline::PointwiseMeshDistance(scored, t.truth.V);
      cd = pipeline::ChamferDistance(scored, t.truth.V);
      status = !pmd.ok() ? pmd.status() : cd.status();
    }
    if (!status.ok()) {
      std::fprintf(stderr, "triplet %s: %s\n", t.id.c_str(), status.ToString().c_str());
      return 3;
    }
    const bool has_out = runner != nullptr || written[i].has_value();
    std::printf("%-4s %10.2f %10.2f  %s\n", t.id.c_str(), *pmd * pipeline::kMetricReportScale,
                *cd * pipeline::kMetricReportScale, has_out ? "output" : "source");
    pmd_sum += *pmd;
    cd_sum += *cd;
    outputs += has_out;
  }
  const int count = static_cast<int>(triplets.size());
  std::printf("mean over %d triplets (%d with output): PMD %.2f  CD %.2f  (x1e-4)\n", count,
              outputs, pmd_sum / count * pipeline::kMetricReportScale,
              cd_sum / count * pipeline::kMetricReportScale);
  return 0;
}

int Run() {
  at::set_num_threads(1);
  absl::StatusOr<std::optional<pipeline::UpAxis>> forward =
      pipeline::ParseForwardAxis(absl::GetFlag(FLAGS_forward), pipeline::UpAxis::kPlusY);
  if (!forward.ok()) {
    std::fprintf(stderr, "--forward: %s\n", std::string(forward.status().message()).c_str());
    return 2;
  }
  const pipeline::MeshOrientation orientation{pipeline::UpAxis::kPlusY, *forward};
  if (!absl::GetFlag(FLAGS_triplets).empty()) return ScoreTriplets(absl::GetFlag(FLAGS_triplets), orientation);
  const std::string root = absl::GetFlag(FLAGS_data);
  if (root.empty()) {
    std::fprintf(stderr, "give --data (a posetransfer-synth folder) or --triplets DIR\n");
    return 2;
  }
  std::unique_ptr<pipeline::PoseTransferRunner> runner;
  absl::StatusOr<pipeline::TransferMethod> method;
  if (absl::GetFlag(FLAGS_method) == "model") {
    auto loaded = LoadRunner();
    if (!loaded.ok()) {
      std::fprintf(stderr, "%s\n", loaded.status().ToString().c_str());
      return 3;
    }
    runner = std::move(*loaded);
    absl::StatusOr<Labelled> labelled =
        ParseLabelledKeypoints(absl::GetFlag(FLAGS_labelled_keypoints));
    if (!labelled.ok()) {
      std::fprintf(stderr, "%s\n", std::string(labelled.status().message()).c_str());
      return 2;
    }
    labelled->weights = absl::GetFlag(FLAGS_labelled_weights);
    method = ModelMethod(runner.get(), orientation, *labelled);
  } else {
    method = pipeline::BuiltinMethod(absl::GetFlag(FLAGS_method));
  }
  if (!method.ok()) {
    std::fprintf(stderr, "%s\n", std::string(method.status().message()).c_str());
    return 2;
  }
  const std::string preview = absl::GetFlag(FLAGS_preview);
  if (!preview.empty()) std::filesystem::create_directories(preview);
  nlohmann::json report_json = {{"method", absl::GetFlag(FLAGS_method)}, {"lists", {}}};
  if (!absl::GetFlag(FLAGS_labelled_keypoints).empty()) {
    report_json["labelled_keypoints"] = absl::GetFlag(FLAGS_labelled_keypoints);
  }
  if (absl::GetFlag(FLAGS_labelled_weights)) report_json["labelled_weights"] = true;
  std::printf("method %s on %s\n%-18s %6s %9s %9s %10s %9s %8s %8s %8s\n",
              absl::GetFlag(FLAGS_method).c_str(), root.c_str(), "list", "scored", "PMD", "CD",
              "kp (mm)", "weights", "failed", "skipped", "turned");
  const std::vector<std::string> lists = absl::StrSplit(absl::GetFlag(FLAGS_lists), ',');
  for (const std::string& list : lists) {
    const int preview_count = absl::GetFlag(FLAGS_preview_count);
    auto on_pair = [&](int i, const pipeline::PairInputs& in,
                       const pipeline::TransferOutput& out, const Vertices& truth) {
      if (!preview.empty() && i < preview_count) {
        RenderPreview(absl::StrFormat("%s/%s_%03d.png", preview, list, i), in, out.V, truth);
      }
    };
    absl::StatusOr<pipeline::ListReport> r = pipeline::EvaluateList(root, list, *method, on_pair);
    if (!r.ok()) {
      std::fprintf(stderr, "%s\n", r.status().ToString().c_str());
      return 3;
    }
    std::printf("%-18s %6d %9.3f %9.3f %10s %9s %8d %8d %8s\n", list.c_str(), r->scored, r->pmd,
                r->cd, Optional(r->keypoint_mm, "%.3f").c_str(),
                Optional(r->weight_error, "%.4f").c_str(), r->failures, r->skipped,
                r->facing_pairs > 0 ? absl::StrCat(r->facing_turned).c_str() : "-");
    nlohmann::json pairs = nlohmann::json::array();
    for (const pipeline::PairScore& p : r->pairs) {
      nlohmann::json j = {{"pmd", p.pmd}, {"cd", p.cd}, {"failed", p.failed},
                          {"skipped", p.skipped}};
      if (p.failed) j["error"] = p.error;
      if (p.keypoint_mm) j["keypoint_mm"] = *p.keypoint_mm;
      if (p.weight_error) j["weight_error"] = *p.weight_error;
      if (p.source_facing_deg) j["source_facing_deg"] = *p.source_facing_deg;
      if (p.target_facing_deg) j["target_facing_deg"] = *p.target_facing_deg;
      pairs.push_back(j);
    }
    nlohmann::json summary = {{"pairs", r->pairs.size()}, {"scored", r->scored},
                              {"pmd", r->pmd}, {"cd", r->cd}, {"failures", r->failures},
                              {"skipped", r->skipped}, {"per_pair", pairs}};
    if (r->keypoint_mm) summary["keypoint_mm"] = *r->keypoint_mm;
    for (const auto& [joint, mm] : r->keypoint_mm_by_joint) {
      summary["keypoint_mm_by_joint"][joint] = mm;
    }
    if (r->weight_error) summary["weight_error"] = *r->weight_error;
    if (r->facing_pairs > 0) summary["facing_turned"] = r->facing_turned;
    report_json["lists"][list] = summary;
  }
  std::printf("(PMD and CD x1e-4; keypoint error after centring on the keypoint mean, mm; weights: mean half-L1;\n"
              " turned: pairs with a mesh read facing over 90 degrees from its labels)\n");
  if (!absl::GetFlag(FLAGS_json).empty()) {
    const absl::Status s =
        pipeline::WriteFileAtomically(absl::GetFlag(FLAGS_json), report_json.dump(1));
    if (!s.ok()) {
      std::fprintf(stderr, "%s\n", s.ToString().c_str());
      return 4;
    }
  }
  return 0;
}

}  // namespace
}  // namespace posetransfer::tools

int main(int argc, char** argv) {
  absl::SetProgramUsageMessage("Scores pose-transfer methods on the procedural benchmark.");
  absl::ParseCommandLine(argc, argv);
  return posetransfer::tools::Run();
}
