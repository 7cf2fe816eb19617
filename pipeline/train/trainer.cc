#include "pipeline/train/trainer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <ATen/Parallel.h>
#include <nlohmann/json.hpp>
#include <torch/optim/adamw.h>
#include <torch/serialize.h>

#include "absl/strings/str_cat.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "pipeline/codec/mesh_file.h"
#include "pipeline/common/cpu_count.h"
#include "pipeline/common/file_lock.h"
#include "pipeline/common/file_io.h"
#include "pipeline/common/gradient_spike_guard.h"
#include "pipeline/common/heap_tuning.h"
#include "pipeline/common/status_macros.h"
#include "pipeline/data/mesh_record.h"
#include "pipeline/eval/pair_list.h"
#include "pipeline/geometry/canonical_frame.h"
#include "pipeline/geometry/pose_metrics.h"
#include "pipeline/inference/transfer_with_network.h"
#include "pipeline/kinematics/tensor_convert.h"
#include "pipeline/render/plot.h"
#include "pipeline/skeleton/standard_trees.h"

namespace posetransfer::pipeline {
namespace {

namespace fs = std::filesystem;

std::string SaveRng(const std::mt19937_64& rng) {
  std::ostringstream s;
  s << rng;
  return s.str();
}

at::Tensor StringTensor(const std::string& s) {
  return at::from_blob(const_cast<char*>(s.data()), {static_cast<int64_t>(s.size())}, at::kByte)
      .clone();
}
std::string TensorString(const at::Tensor& t) {
  const at::Tensor c = t.contiguous();
  return std::string(reinterpret_cast<const char*>(c.data_ptr<uint8_t>()), c.numel());
}

// Whether a checkpoint written under `saved` can continue under `current`: everything
// but the step budgets must match, so a run can be extended or cut short and resumed.
bool SameModelAndData(const std::string& saved, const std::string& current) {
  nlohmann::json a = nlohmann::json::parse(saved, nullptr, /*allow_exceptions=*/false);
  nlohmann::json b = nlohmann::json::parse(current, nullptr, /*allow_exceptions=*/false);
  if (a.is_discarded() || b.is_discarded()) return false;
  for (nlohmann::json* j : {&a, &b}) {
    // The schedule may change between runs: it is not the model or its data.
    for (const char* key : {"facing_steps", "label_steps", "steps", "crop_steps", "learning_rate",
                            "whole_learning_rate", "spike_factor"}) {
      j->erase(key);
    }
  }
  return a == b;
}

// A parameter of the facing network or the keypoint detector's own modules (what
// TrainConfig::freeze_detector keeps).
bool ReadsTheMesh(const std::string& parameter) {
  return absl::StartsWith(parameter, "facing_") || absl::StartsWith(parameter, "keypoint_");
}

// The first columns after `step` of log.csv (total, keypoint, skin, cycle, self) over
// the whole run, resumed parts included: rows logged after the last checkpoint of a
// killed run are replaced by the resumed run's rows for the same steps.
void ReadLossCurves(const std::string& csv_path, std::vector<double>& steps,
                    std::vector<std::vector<double>>& curves) {
  std::ifstream in(csv_path);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    const std::vector<std::string> cells = absl::StrSplit(line, ',');
    double values[6];
    bool ok = cells.size() >= 6;
    for (int c = 0; ok && c < 6; ++c) ok = absl::SimpleAtod(cells[static_cast<size_t>(c)], &values[c]);
    if (!ok) continue;
    while (!steps.empty() && steps.back() >= values[0]) {
      steps.pop_back();
      for (std::vector<double>& curve : curves) curve.pop_back();
    }
    steps.push_back(values[0]);
    for (size_t c = 0; c < curves.size(); ++c) curves[c].push_back(values[c + 1]);
  }
}

}  // namespace

absl::Status TrainConfig::Validate() const {
  if (data.empty()) return absl::InvalidArgumentError("data: the synth data set is required");
  if (species != "humanoid" && species != "quadruped") {
    return absl::InvalidArgumentError("species must be humanoid or quadruped");
  }
  if (steps < 0 || facing_steps < 0 || label_steps < 0 || crop_steps < 0 || batch < 1 ||
      points < 16 ||
      learning_rate <= 0 || !(whole_learning_rate >= 0) || !(spike_factor >= 0) ||
      log_every < 1 || checkpoint_every < 1 || validate_every < 1 || validation_pairs < 0) {
    return absl::InvalidArgumentError(
        "batch, points (>= 16), learning_rate and the intervals must be positive; the step "
        "counts, whole_learning_rate and spike_factor must not be negative");
  }
  if (facing_steps + label_steps + steps + crop_steps < 1) {
    return absl::InvalidArgumentError(
        "facing_steps + label_steps + steps + crop_steps must be at least 1");
  }
  if (crop_steps > 0 && (!net.keypoint_crops || facing_steps + label_steps + steps > 0)) {
    return absl::InvalidArgumentError(
        "crop_steps trains the crop refiner alone: it needs keypoint_crops and facing_steps, "
        "label_steps and steps 0");
  }
  if (crop_steps > 0 && freeze_detector) {
    return absl::InvalidArgumentError(
        "crop_steps trains only the crop refiner already: leave out freeze_detector");
  }
  if (!(loss.crop_noise >= 0 && loss.crop_noise <= 0.5)) {
    return absl::InvalidArgumentError("crop_noise must be in [0, 0.5] (canonical units)");
  }
  if (!(loss.crop_detected_share >= 0 && loss.crop_detected_share <= 1)) {
    return absl::InvalidArgumentError("crop_detected_share must be in [0, 1]");
  }
  if (loss.crop_rounds < 1 || loss.crop_rounds > kMaxKeypointCropRounds) {
    return absl::InvalidArgumentError(
        absl::StrCat("crop_rounds must be 1 to ", kMaxKeypointCropRounds));
  }
  if (loss.runner_keypoints && label_steps + steps == 0) {
    return absl::InvalidArgumentError(
        "runner_keypoints changes only the label and whole-model phases: give label_steps or "
        "steps");
  }
  if (loss.bone_side_check && steps == 0) {
    return absl::InvalidArgumentError(
        "bone_side_check changes only the whole-model phase: give steps");
  }
  PT_RETURN_IF_ERROR(net.Validate());
  if (!(augment.surface_fraction >= 0 && augment.surface_fraction <= 1)) {
    return absl::InvalidArgumentError("surface_fraction must be in [0, 1]");
  }
  if (!(augment.max_tilt_degrees >= 0 && augment.max_tilt_degrees <= 180)) {
    return absl::InvalidArgumentError("max_tilt must be in [0, 180] degrees");
  }
  if (!(augment.head_cut >= 0 && augment.head_cut <= 1)) {
    return absl::InvalidArgumentError("head_cut must be in [0, 1]");
  }
  if (!(augment.lower_crop >= 0 && augment.lower_crop <= 1)) {
    return absl::InvalidArgumentError("lower_crop must be in [0, 1]");
  }
  if (!(augment.pitch_share >= 0 && augment.pitch_share <= 1)) {
    return absl::InvalidArgumentError("pitch_share must be in [0, 1]");
  }
  if (!(augment.max_pitch_degrees >= 0 && augment.max_pitch_degrees <= 180)) {
    return absl::InvalidArgumentError("max_pitch must be in [0, 180] degrees");
  }
  if (!(augment.extra_share <= 1)) {
    return absl::InvalidArgumentError("extra_share must be in [0, 1] (or negative: uniform)");
  }
  if (augment.extra_share >= 0 && extra_data.empty()) {
    return absl::InvalidArgumentError("extra_share needs extra_data (the roots it draws from)");
  }
  if (freeze_detector && facing_steps > 0) {
    return absl::InvalidArgumentError(
        "freeze_detector leaves the facing warm-up nothing to train: give facing_steps 0");
  }
  if (freeze_detector && label_steps > 0 && !(loss.skin > 0)) {
    return absl::InvalidArgumentError(
        "freeze_detector with skin_weight 0 leaves the label phase nothing to train: give "
        "label_steps 0");
  }
  if (!(loss.labelled_self >= 0) || !std::isfinite(loss.labelled_self)) {
    return absl::InvalidArgumentError("labelled_self_weight must be finite and not negative");
  }
  if (min_points != 0 && (min_points < 16 || min_points > points)) {
    return absl::InvalidArgumentError("min_points must be 0 or in [16, points]");
  }
  PT_RETURN_IF_ERROR(distributed.Validate());
  if (batch % distributed.world_size != 0) {
    return absl::InvalidArgumentError("batch must be a multiple of world_size");
  }
  return absl::OkStatus();
}

std::string TrainConfig::ToJson() const {
  nlohmann::json j = {{"preset", preset},
                      {"data", data},
                      {"species", species},
                      {"name", name},
                      {"facing_steps", facing_steps},
                      {"label_steps", label_steps},
                      {"steps", steps},
                      {"batch", batch},
                      {"points", points},
                      {"min_points", min_points},
                      {"learning_rate", learning_rate},
                      {"whole_learning_rate", whole_learning_rate},
                      {"spike_factor", spike_factor},
                      {"weight_decay", weight_decay},
                      {"seed", seed},
                      {"network",
                       {{"local_width", net.local_width},
                        {"global_width", net.global_width},
                        {"hidden_width", net.hidden_width},
                        {"keypoint_neighbours", net.keypoint_neighbours},
                        {"facing_points", net.facing_points},
                        {"facing_neighbours", net.facing_neighbours},
                        {"surface_samples", net.surface_samples}}},
                      {"loss",
                       {{"keypoint", loss.keypoint},
                        {"skin", loss.skin},
                        {"cycle", loss.cycle},
                        {"self", loss.self},
                        {"edge", loss.edge},
                        {"gmm_temperature", loss.gmm_temperature},
                        {"facing", loss.facing},
                        {"facing_jitter", loss.facing_jitter}}},
                      {"augment",
                       {{"max_anisotropy", augment.max_anisotropy},
                        {"noise", augment.noise},
                        {"random_yaw", augment.random_yaw},
                        {"surface_fraction", augment.surface_fraction}}}};
  // Only when set: configurations (and checkpoints) made before the option stay equal.
  if (augment.max_tilt_degrees > 0) j["augment"]["max_tilt_degrees"] = augment.max_tilt_degrees;
  if (augment.head_cut > 0) j["augment"]["head_cut"] = augment.head_cut;
  if (augment.lower_crop > 0) j["augment"]["lower_crop"] = augment.lower_crop;
  if (augment.pitch_share > 0) {
    j["augment"]["pitch_share"] = augment.pitch_share;
    j["augment"]["max_pitch_degrees"] = augment.max_pitch_degrees;
  }
  if (augment.extra_share >= 0) j["augment"]["extra_share"] = augment.extra_share;
  if (loss.labelled_self > 0) j["loss"]["labelled_self"] = loss.labelled_self;
  if (freeze_detector) j["freeze_detector"] = true;
  if (loss.runner_keypoints) j["loss"]["runner_keypoints"] = true;
  if (loss.bone_side_check) j["loss"]["bone_side_check"] = true;
  if (crop_steps > 0) {
    j["crop_steps"] = crop_steps;
    j["loss"]["crop_noise"] = loss.crop_noise;
    j["loss"]["crop_detected_share"] = loss.crop_detected_share;
    j["loss"]["crop_rounds"] = loss.crop_rounds;
  }
  if (net.keypoint_refinement) j["network"]["keypoint_refinement"] = true;
  if (net.keypoint_crops) j["network"]["keypoint_crops"] = true;
  if (net.keypoint_context_layers > 0) {
    j["network"]["keypoint_context_layers"] = net.keypoint_context_layers;
  }
  if (net.facing_check) {
    j["network"]["facing_check"] = true;
    j["loss"]["facing_check"] = loss.facing_check;
  }
  if (!init_from.empty()) j["init_from"] = init_from;
  return j.dump();
}

absl::StatusOr<TrainConfig> PresetConfig(const std::string& preset) {
  TrainConfig c;
  c.preset = preset;
  c.spike_factor = 10;
  if (preset == "quick") {
    c.facing_steps = 100;
    c.label_steps = 150;
    c.steps = 150;
    c.batch = 2;
    c.points = 384;
    c.min_points = 256;
    c.net = {32, 128, 64};
    c.checkpoint_every = 50;
    c.validate_every = 100;
    c.validation_pairs = 4;
  } else if (preset == "default") {
    c.facing_steps = 12000;
    c.label_steps = 5000;
    c.steps = 600;
    c.whole_learning_rate = 3e-4;
    c.batch = 4;
    c.points = 1024;
    c.min_points = 384;
    c.checkpoint_every = 200;
    c.validate_every = 1000;
    c.validation_pairs = 16;
    c.net.keypoint_refinement = true;
  } else {
    return absl::NotFoundError(absl::StrCat("unknown preset '", preset, "' (quick, default)"));
  }
  return c;
}

double LearningRate(const TrainConfig& config, int64_t step) {
  int64_t begin = 0, length = config.facing_steps;
  double lr = config.learning_rate;
  if (step >= config.facing_steps) {
    begin = config.facing_steps;
    length = config.label_steps;
  }
  if (step >= config.facing_steps + config.label_steps) {
    begin = config.facing_steps + config.label_steps;
    length = config.steps;
    if (config.whole_learning_rate > 0) lr = config.whole_learning_rate;
  }
  if (step >= config.facing_steps + config.label_steps + config.steps) {
    begin = config.facing_steps + config.label_steps + config.steps;
    length = config.crop_steps;
    lr = config.learning_rate;
  }
  for (double f : {0.5, 0.7, 0.85, 0.95}) {
    if (step - begin >= static_cast<int64_t>(f * static_cast<double>(length))) lr *= 0.3;
  }
  return lr;
}

std::string PhaseCheckpointPath(const std::string& work_dir, int64_t step) {
  return absl::StrCat(work_dir, "/checkpoint_step", step, ".pt");
}

std::string TrainCommand(const TrainConfig& config) {
  std::string command =
      absl::StrFormat("posetransfer-train --preset %s --data %s --species %s --name %s --seed %d",
                      config.preset, config.data, config.species, config.name, config.seed);
  const absl::StatusOr<TrainConfig> preset = PresetConfig(config.preset);
  if (!preset.ok()) return command;
  auto add = [&](const char* flag, double value, double preset_value) {
    if (value != preset_value) absl::StrAppend(&command, " --", flag, " ", value);
  };
  add("facing_steps", config.facing_steps, preset->facing_steps);
  add("label_steps", config.label_steps, preset->label_steps);
  add("steps", config.steps, preset->steps);
  add("crop_steps", config.crop_steps, preset->crop_steps);
  add("batch", config.batch, preset->batch);
  add("validation_pairs", config.validation_pairs, preset->validation_pairs);
  add("learning_rate", config.learning_rate, preset->learning_rate);
  add("whole_learning_rate", config.whole_learning_rate, preset->whole_learning_rate);
  add("spike_factor", config.spike_factor, preset->spike_factor);
  add("facing_points", config.net.facing_points, preset->net.facing_points);
  add("facing_neighbours", config.net.facing_neighbours, preset->net.facing_neighbours);
  add("surface_samples", config.net.surface_samples, preset->net.surface_samples);
  add("keypoint_refinement", config.net.keypoint_refinement, preset->net.keypoint_refinement);
  add("keypoint_context_layers", config.net.keypoint_context_layers,
      preset->net.keypoint_context_layers);
  add("facing_check", config.net.facing_check, preset->net.facing_check);
  add("keypoint_crops", config.net.keypoint_crops, preset->net.keypoint_crops);
  add("crop_noise", config.loss.crop_noise, preset->loss.crop_noise);
  add("crop_detected_share", config.loss.crop_detected_share, preset->loss.crop_detected_share);
  add("crop_rounds", config.loss.crop_rounds, preset->loss.crop_rounds);
  if (!config.init_from.empty()) absl::StrAppend(&command, " --init_from ", config.init_from);
  if (config.freeze_detector) absl::StrAppend(&command, " --freeze_detector");
  if (config.loss.runner_keypoints) absl::StrAppend(&command, " --runner_keypoints");
  if (config.loss.bone_side_check) absl::StrAppend(&command, " --train_bone_side_check");
  if (!config.extra_data.empty()) {
    absl::StrAppend(&command, " --extra_data ", absl::StrJoin(config.extra_data, ","));
  }
  add("surface_fraction", config.augment.surface_fraction, preset->augment.surface_fraction);
  add("max_tilt", config.augment.max_tilt_degrees, preset->augment.max_tilt_degrees);
  add("head_cut", config.augment.head_cut, preset->augment.head_cut);
  add("lower_crop", config.augment.lower_crop, preset->augment.lower_crop);
  add("pitch_share", config.augment.pitch_share, preset->augment.pitch_share);
  add("max_pitch", config.augment.max_pitch_degrees, preset->augment.max_pitch_degrees);
  add("extra_share", config.augment.extra_share, preset->augment.extra_share);
  add("skin_weight", config.loss.skin, preset->loss.skin);
  add("cycle_weight", config.loss.cycle, preset->loss.cycle);
  add("self_weight", config.loss.self, preset->loss.self);
  add("labelled_self_weight", config.loss.labelled_self, preset->loss.labelled_self);
  add("facing_weight", config.loss.facing, preset->loss.facing);
  return command;
}

absl::StatusOr<std::string> CopyParametersFrom(PoseTransferNet& net, const std::string& directory) {
  PT_ASSIGN_OR_RETURN(const LoadedModel from, LoadModelVersion(directory));
  if (from.tree != net->tree().name()) {
    return absl::InvalidArgumentError(absl::StrCat(directory, " is a ", from.tree,
                                                   " model; this run trains ", net->tree().name()));
  }
  const torch::OrderedDict<std::string, at::Tensor> source = from.net->named_parameters();
  int copied = 0;
  std::vector<std::string> fresh;
  torch::NoGradGuard no_grad;
  for (auto& p : net->named_parameters()) {
    const at::Tensor* s = source.find(p.key());
    if (s == nullptr) {
      fresh.push_back(p.key());
      continue;
    }
    if (!s->sizes().equals(p.value().sizes())) {
      return absl::InvalidArgumentError(absl::StrCat(
          directory, ": ", p.key(), " has another shape there (its network widths differ)"));
    }
    p.value().copy_(*s);
    ++copied;
  }
  return absl::StrFormat("initialised %d of %d parameters from %s%s", copied, copied + fresh.size(),
                         directory, fresh.empty() ? "" : "; new: " + absl::StrJoin(fresh, ", "));
}

absl::StatusOr<FacingValidation> ValidateFacing(PoseTransferNet& net, const std::string& root,
                                                const std::string& list, int count) {
  PT_ASSIGN_OR_RETURN(const std::vector<PairEntry> pairs, ReadPairList(root, list));
  const EvalModeGuard eval_mode(net);
  FacingValidation v;
  double error_sum = 0;
  int turned = 0;
  for (size_t i = 0; i < pairs.size() && static_cast<int>(i) < count; ++i) {
    for (const std::string& base : {pairs[i].source, pairs[i].target}) {
      PT_ASSIGN_OR_RETURN(const AttributedMesh mesh, ReadMeshFile(base + ".drc"));
      PT_ASSIGN_OR_RETURN(const MeshLabels labels, ReadMeshLabels(base));
      PT_ASSIGN_OR_RETURN(const CanonicalFrame frame,
                          FitCanonicalFrame(mesh.mesh.V, UpAxis::kPlusY));
      torch::NoGradGuard no_grad;
      // The canonical frame only moves and scales: the labels' yaw is the same in it.
      const NetworkInputs in = CanonicalInputs(net, mesh.mesh, frame);
      const at::Tensor estimate = net->Analyze(in.points, {}, false, in.samples).facing;
      const at::Tensor label =
          FacingFromJoints(net->tree(), JointsToTensor(labels.keypoints).to(at::kFloat));
      const double cos_error =
          (estimate / estimate.norm().clamp_min(1e-9) * label).sum().item<double>();
      const double error = std::acos(std::clamp(cos_error, -1.0, 1.0)) * 180.0 / M_PI;
      error_sum += error;
      turned += error > 90.0;
      ++v.meshes;
    }
  }
  if (v.meshes == 0) return absl::NotFoundError(absl::StrCat("no validation pairs in ", list));
  v.mean_error_deg = error_sum / v.meshes;
  v.turned_fraction = static_cast<double>(turned) / v.meshes;
  return v;
}

absl::StatusOr<double> ValidationPmd(PoseTransferNet& net, const std::string& root,
                                     const std::string& list, int count) {
  PT_ASSIGN_OR_RETURN(const std::vector<PairEntry> pairs, ReadPairList(root, list));
  const EvalModeGuard eval_mode(net);
  double sum = 0;
  int n = 0;
  for (const PairEntry& p : pairs) {
    if (n >= count) break;
    PT_ASSIGN_OR_RETURN(const AttributedMesh s, ReadMeshFile(p.source + ".drc"));
    PT_ASSIGN_OR_RETURN(const AttributedMesh t, ReadMeshFile(p.target + ".drc"));
    PT_ASSIGN_OR_RETURN(const AttributedMesh g, ReadMeshFile(p.truth + ".drc"));
    PT_ASSIGN_OR_RETURN(const RunnerResult r, TransferWithNetwork(net, s.mesh, t.mesh, {}));
    PT_ASSIGN_OR_RETURN(const double pmd, PointwiseMeshDistance(r.V, g.mesh.V));
    sum += pmd * kMetricReportScale;
    ++n;
  }
  if (n == 0) return absl::NotFoundError(absl::StrCat("no validation pairs in ", list));
  return sum / n;
}

absl::StatusOr<PublishedModel> Train(const TrainConfig& input,
                                     const std::function<void(const std::string&)>& progress) {
  TrainConfig config = input;
  PT_RETURN_IF_ERROR(config.Validate());
  if (config.name.empty()) config.name = config.species;
  if (config.work_dir.empty()) config.work_dir = "work/" + config.name;
  // One process per rank and work dir: two runs sharing one would overwrite each other's
  // checkpoints and log.
  std::error_code error;
  fs::create_directories(config.work_dir, error);
  const int rank = config.distributed.rank;
  const absl::StatusOr<std::unique_ptr<FileLock>> lock =
      FileLock::Acquire(absl::StrCat(config.work_dir, "/lock.rank", rank));
  if (lock.status().code() == absl::StatusCode::kFailedPrecondition) {
    return absl::FailedPreconditionError(
        absl::StrCat("another run (rank ", rank, ") is using --work_dir ", config.work_dir,
                     "; wait for it to end or pick another --work_dir"));
  }
  PT_RETURN_IF_ERROR(lock.status());
  auto say = [&](const std::string& line) {
    if (progress) progress(line);
  };
  at::set_num_threads(config.threads > 0 ? config.threads : UsableCpuCount());
  KeepFreedMemoryForReuse();
  at::manual_seed(config.seed);
  PT_ASSIGN_OR_RETURN(const TrainingSet set,
                      TrainingSet::Load(config.data, config.species, config.extra_data));
  PT_ASSIGN_OR_RETURN(const KinematicTree* tree, StandardTree(set.tree));
  say(absl::StrFormat("training %s on %d %s identities (%s)", config.name,
                      set.identities.size(), config.species, set.tree));

  const DistributedOptions& dist = config.distributed;
  const bool lead = dist.rank == 0;
  std::unique_ptr<GradientAllReduce> group;
  if (dist.world_size > 1) {
    PT_ASSIGN_OR_RETURN(group, GradientAllReduce::Create(dist));
    say(absl::StrFormat("rank %d of %d joined %s:%d", dist.rank, dist.world_size,
                        dist.master_addr, dist.master_port));
  }
  const int local_batch = config.batch / dist.world_size;

  PoseTransferNet net(*tree, config.net);
  std::vector<at::Tensor> trained;
  for (auto& p : net->named_parameters()) {
    if ((config.freeze_detector && ReadsTheMesh(p.key())) ||
        (config.crop_steps > 0 && !absl::StartsWith(p.key(), "keypoint_crop_"))) {
      p.value().requires_grad_(false);
    } else {
      trained.push_back(p.value());
    }
  }
  auto make_optimizer = [&] {
    return std::make_unique<torch::optim::AdamW>(
        trained,
        torch::optim::AdamWOptions(config.learning_rate).weight_decay(config.weight_decay));
  };
  std::unique_ptr<torch::optim::AdamW> optimizer = make_optimizer();
  std::mt19937_64 rng(config.seed);
  GradientSpikeGuard spike_guard(config.spike_factor);
  int64_t step = 0;
  const std::string checkpoint = config.work_dir + "/checkpoint.pt";
  const std::string config_json = config.ToJson();
  if (fs::exists(checkpoint)) {
    try {
      torch::serialize::InputArchive archive;
      archive.load_from(checkpoint);
      at::Tensor saved_config, saved_step, saved_rng;
      archive.read("config", saved_config);
      if (SameModelAndData(TensorString(saved_config), config_json)) {
        net->load(archive);
        torch::serialize::InputArchive optimizer_archive;
        archive.read("optimizer", optimizer_archive);
        optimizer->load(optimizer_archive);
        archive.read("step", saved_step);
        archive.read("rng", saved_rng);
        step = saved_step.item<int64_t>();
        std::istringstream(TensorString(saved_rng)) >> rng;
        at::Tensor saved_norms;  // absent from checkpoints older than the guard
        if (archive.try_read("grad_norms", saved_norms)) {
          saved_norms = saved_norms.to(at::kDouble).contiguous();
          spike_guard.Restore({saved_norms.data_ptr<double>(),
                               saved_norms.data_ptr<double>() + saved_norms.numel()});
        }
        say(absl::StrCat("resumed from ", checkpoint, " at step ", step));
      } else {
        say(absl::StrCat(checkpoint, " belongs to another configuration; starting afresh"));
      }
    } catch (const std::exception& e) {
      say(absl::StrCat("ignoring unreadable checkpoint ", checkpoint, ": ", e.what()));
      at::manual_seed(config.seed);
      net = PoseTransferNet(*tree, config.net);
      optimizer = make_optimizer();
      rng.seed(config.seed);
      step = 0;
    }
  }
  if (step == 0 && !config.init_from.empty()) {
    absl::StatusOr<std::string> copied = CopyParametersFrom(net, config.init_from);
    if (!copied.ok()) {
      return absl::Status(copied.status().code(),
                          absl::StrCat("--init_from: ", copied.status().message()));
    }
    say(*copied);
  }
  auto save_checkpoint = [&]() -> absl::Status {
    if (!lead) return absl::OkStatus();
    try {
      torch::serialize::OutputArchive archive;
      net->save(archive);
      torch::serialize::OutputArchive optimizer_archive;
      optimizer->save(optimizer_archive);
      archive.write("optimizer", optimizer_archive);
      archive.write("config", StringTensor(config_json));
      archive.write("step", at::tensor(step, at::kLong));
      archive.write("rng", StringTensor(SaveRng(rng)));
      const std::vector<double> norms = spike_guard.History();
      archive.write("grad_norms", at::tensor(at::ArrayRef<double>(norms), at::kDouble));
      archive.save_to(checkpoint + ".tmp");
    } catch (const std::exception& e) {
      return absl::InternalError(absl::StrCat("checkpoint: ", e.what()));
    }
    fs::rename(checkpoint + ".tmp", checkpoint, error);
    return error ? absl::InternalError("cannot move the checkpoint into place") : absl::OkStatus();
  };

  const std::string csv_path = config.work_dir + "/log.csv";
  std::ofstream csv;
  if (lead) csv.open(csv_path, step == 0 ? std::ios::trunc : std::ios::app);
  if (lead && step == 0) csv << "step,total,keypoint,skin,cycle,self,edge,facing,coarse_keypoint,grad_norm,skipped,lr,steps_per_s,val_pmd,facing_check,labelled_self,crop_keypoint\n";
  const std::string list = config.species;
  double last_val = -1;
  auto start = std::chrono::steady_clock::now();
  const int64_t first_step = step;
  const int64_t whole_model_from = config.facing_steps + config.label_steps;
  const int64_t crop_from = whole_model_from + config.steps;
  const int64_t total_steps = crop_from + config.crop_steps;
  AugmentOptions augment = config.augment;
  // The crop refiner reads dense samples: in its phase, and where the other phases read
  // keypoints as a runner does.
  if (config.crop_steps > 0 || (config.loss.runner_keypoints && config.net.keypoint_crops)) {
    augment.dense_samples = kCropSamples;
  }
  augment.normals = config.loss.bone_side_check;
  std::uniform_int_distribution<int> point_count(config.min_points > 0 ? config.min_points : config.points,
                                                 config.points);
  int64_t skipped = 0;  // updates skipped since the last log row
  while (step < total_steps) {
    // Each phase's loss has gradients of its own size.
    if (step == config.facing_steps || step == whole_model_from || step == crop_from) {
      spike_guard.Reset();
    }
    const double lr = LearningRate(config, step);
    for (auto& group : optimizer->param_groups()) {
      static_cast<torch::optim::AdamWOptions&>(group.options()).lr(lr);
    }
    // Every rank draws the same global batch and takes its own rows of it.
    const TrainingBatch batch =
        SliceBatch(SampleBatch(set, config.batch, point_count(rng), augment, rng),
                   static_cast<int64_t>(dist.rank) * local_batch, local_batch);
    const StepLosses l = step < config.facing_steps ? ComputeFacingLosses(net, batch)
                         : step < whole_model_from ? ComputeLabelLosses(net, batch, config.loss)
                         : step < crop_from        ? ComputeLosses(net, batch, config.loss)
                                                   : ComputeCropLosses(net, batch, config.loss);
    optimizer->zero_grad();
    l.total.backward();
    if (group) PT_RETURN_IF_ERROR(group->AverageGradients(net->parameters()));
    // The norm before clipping: a jump in it is the first sign of a run going astray.
    const double grad_norm = torch::nn::utils::clip_grad_norm_(net->parameters(), 1.0);
    if (spike_guard.Accept(grad_norm)) {
      optimizer->step();
    } else {
      ++skipped;
      say(absl::StrFormat("step %d: skipped the update, gradient norm %.4g > %g x median %.4g",
                          step + 1, grad_norm, config.spike_factor, spike_guard.last_median()));
    }
    ++step;
    if (lead && step == config.facing_steps) {
      absl::StatusOr<FacingValidation> v =
          ValidateFacing(net, config.data, list, std::max(config.validation_pairs, 1));
      if (v.ok()) {
        say(absl::StrFormat(
            "facing on %d held-out meshes: mean error %.1f degrees, %.1f%% turned over 90",
            v->meshes, v->mean_error_deg, 100 * v->turned_fraction));
      }
    }
    if (lead && config.validation_pairs > 0 && step > whole_model_from &&
        ((step - whole_model_from) % config.validate_every == 0 || step == total_steps)) {
      absl::StatusOr<double> val = ValidationPmd(net, config.data, list, config.validation_pairs);
      last_val = val.ok() ? *val : -1;
    }
    if (lead && (step % config.log_every == 0 || step == total_steps)) {
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const double rate = (step - first_step) / std::max(seconds, 1e-9);
      const double eta = (total_steps - step) / std::max(rate, 1e-9);
      const double values[] = {l.total.item<double>(), l.keypoint.item<double>(), l.skin.item<double>(),
                               l.cycle.item<double>(), l.self.item<double>(), l.edge.item<double>(),
                               l.facing.item<double>(), l.coarse_keypoint.item<double>(),
                               l.facing_check.item<double>(), l.labelled_self.item<double>(),
                               l.crop_keypoint.item<double>()};
      csv << absl::StrFormat("%d,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.4g,%d,%.3g,%.3f,%s,%.6g,%.6g,%.6g\n", step,
                             values[0], values[1], values[2], values[3], values[4], values[5],
                             values[6], values[7], grad_norm, skipped, lr, rate,
                             last_val >= 0 ? absl::StrFormat("%.3f", last_val) : "", values[8],
                             values[9], values[10])
          << std::flush;
      skipped = 0;
      say(absl::StrFormat(
          "step %d/%d  loss %.4g (kp %.3g skin %.3g cycle %.3g self %.3g%s%s facing %.3g%s)  grad %.3g  %.2f steps/s  ETA %.0f s%s",
          step, total_steps, values[0], values[1], values[2], values[3], values[4],
          config.loss.labelled_self > 0 ? absl::StrFormat(" labelled %.3g", values[9]) : "",
          config.crop_steps > 0 ? absl::StrFormat(" crop %.3g", values[10]) : "", values[6],
          config.net.facing_check ? absl::StrFormat(" check %.3g", values[8]) : "", grad_norm, rate, eta,
          last_val >= 0 ? absl::StrFormat("  val PMD %.2f", last_val) : ""));
    }
    if (step % config.checkpoint_every == 0) PT_RETURN_IF_ERROR(save_checkpoint());
    if (lead && (step == config.facing_steps || step == whole_model_from) && step < total_steps) {
      // A copy at each phase boundary, so a later phase can be run again (with another
      // budget) without the earlier ones: copy it over checkpoint.pt and resume.
      if (step % config.checkpoint_every != 0) PT_RETURN_IF_ERROR(save_checkpoint());
      fs::copy_file(checkpoint, PhaseCheckpointPath(config.work_dir, step),
                    fs::copy_options::overwrite_existing, error);
      if (error) return absl::InternalError(absl::StrCat("cannot copy the checkpoint: ", error.message()));
    }
  }
  PT_RETURN_IF_ERROR(save_checkpoint());
  if (group) PT_RETURN_IF_ERROR(group->Barrier());
  if (!lead) return PublishedModel{};
  csv.close();
  std::vector<std::vector<double>> curves(5);
  std::vector<double> curve_steps;
  ReadLossCurves(csv_path, curve_steps, curves);
  if (!curve_steps.empty()) {
    (void)WriteLossCurvePng(config.work_dir + "/loss_curve.png", curve_steps, curves,
                            {"total", "keypoint", "skin", "cycle", "self"});
  }

  // The loop validated the final step already unless it was resumed there or failed (or
  // had no pairs to read: a version's metrics read at least one, and say how many).
  const int published_pairs = std::max(config.validation_pairs, 1);
  double val_pmd = last_val;
  if (val_pmd < 0) {
    PT_ASSIGN_OR_RETURN(val_pmd, ValidationPmd(net, config.data, list, published_pairs));
  }
  PT_ASSIGN_OR_RETURN(const FacingValidation facing,
                      ValidateFacing(net, config.data, list, published_pairs));
  nlohmann::json metrics = {{"validation_pmd", val_pmd},
                            {"validation_facing_error_deg", facing.mean_error_deg},
                            {"validation_facing_turned", facing.turned_fraction},
                            {"validation_list", list},
                            {"validation_pairs", published_pairs},
                            {"steps", step}};
  nlohmann::json training = nlohmann::json::parse(config_json);
  training["command"] = TrainCommand(config);
  net->eval();
  PT_ASSIGN_OR_RETURN(PublishedModel published,
                      PublishModelVersion(config.model_root, config.name, net, training.dump(),
                                          metrics.dump()));
  say(absl::StrFormat("published %s (validation PMD %.3f)", published.directory, val_pmd));
  return published;
}

}  // namespace posetransfer::pipeline
