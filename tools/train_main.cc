// posetransfer-train: trains a pose-transfer model on the procedural data set and
// publishes it into a model repository.
//
//   posetransfer-train --data out/demo/data --species humanoid --preset default
//                      [--model_root models] [--name humanoid] [--steps N] [--seed N]
// Killed runs resume from WORK_DIR/checkpoint.pt when started again with the same flags.
// --config FILE: a JSON object of these flags' names and values (e.g. {"preset": "quick",
// "steps": 500}); flags given on the command line override it.
// Data-parallel: start one process per rank with --world_size W --rank R (or torchrun's
// WORLD_SIZE / RANK / MASTER_ADDR / MASTER_PORT), all with the same flags and work dir.
#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/flags/reflection.h"
#include "absl/flags/usage.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "pipeline/common/file_io.h"
#include "pipeline/train/trainer.h"

ABSL_FLAG(std::string, config, "", "JSON file of settings (flag names -> values); flags override it.");
ABSL_FLAG(std::string, data, "", "posetransfer-synth data set (required).");
ABSL_FLAG(std::string, extra_data, "",
          "More training identities: comma-separated roots whose train/ folders hold mesh "
          "records of the species' tree (posetransfer-zeroad train); validation stays on "
          "--data.");
ABSL_FLAG(std::string, species, "humanoid", "humanoid or quadruped.");
ABSL_FLAG(std::string, preset, "default", "quick (minutes, for tests) or default.");
ABSL_FLAG(std::string, model_root, "models", "Model repository root to publish into.");
ABSL_FLAG(std::string, name, "", "Model name (default: the species).");
ABSL_FLAG(std::string, work_dir, "", "Checkpoints and logs (default: work/NAME).");
ABSL_FLAG(int64_t, steps, -1,
          "Override the preset's whole-model steps (0: end after the label phase).");
ABSL_FLAG(uint64_t, seed, 1, "Seed of initialisation and sampling.");
ABSL_FLAG(int, threads, 0, "LibTorch threads; 0 = the CPUs this process may use.");
ABSL_FLAG(int64_t, facing_steps, -1, "Override the preset's facing warm-up steps.");
ABSL_FLAG(int64_t, label_steps, -1, "Override the preset's label-phase steps (keypoints, facing, skinning; no transfers).");
ABSL_FLAG(int, facing_points, 0, "Override the facing network's point count (0 = the preset's).");
ABSL_FLAG(int, facing_neighbours, 0,
          "Override the facing network's neighbours per point (0 = the preset's).");
ABSL_FLAG(int, surface_samples, -1,
          "Override the surface points the facing network and detector read of a client's mesh "
          "(0 = its vertices).");
ABSL_FLAG(bool, freeze_detector, false,
          "Train only the skinning, twist and refinement networks (and their point "
          "encoder): the facing network and the keypoint detector keep the parameters they "
          "start with (from --init_from). Needs --facing_steps 0, and --label_steps 0 with "
          "--skin_weight 0.");
ABSL_FLAG(int, keypoint_refinement, -1,
          "1 = a second keypoint-detector stage that corrects the first's keypoints, 0 = none "
          "(-1 = the preset's).");
ABSL_FLAG(int, keypoint_context_layers, -1,
          "Context layers of the keypoint detector's edge encoder (each over every point's "
          "nearest in feature space; they start adding nothing, so --init_from a model "
          "without them starts as it was); 0 = none (-1 = the preset's).");
ABSL_FLAG(int, keypoint_crops, -1,
          "1 = a crop refiner that corrects each keypoint from the dense surface samples "
          "nearest to it (starts as the identity; trained by --crop_steps), 0 = none (-1 = "
          "the preset's).");
ABSL_FLAG(int64_t, crop_steps, -1,
          "Steps of the crop phase, which trains only the crop refiner (needs "
          "--keypoint_crops 1 and --facing_steps 0 --label_steps 0 --steps 0).");
ABSL_FLAG(double, crop_noise, -1,
          "The crop phase's largest standard deviation of a crop centre's noise about its "
          "label, per axis, canonical units (the preset's: 0.03).");
ABSL_FLAG(double, crop_detected_share, -1,
          "Share of the crop phase's meshes whose crops are centred on the detector's own "
          "(placed) keypoints instead of label + noise, in [0, 1] (the preset's: 0).");
ABSL_FLAG(int, crop_rounds, -1,
          "Rounds of the crop refiner per crop in the crop phase, each from the last one's "
          "keypoints, as a runner's rounds (the preset's: 1).");
ABSL_FLAG(bool, runner_keypoints, false,
          "In the label and whole-model phases, the skinning, twist and refinement networks "
          "read each mesh's keypoints as a runner reads them (joint placement and the crop "
          "refiner's rounds after the detector; the detector's gradients pass straight "
          "through). Needs --label_steps or --steps.");
ABSL_FLAG(bool, train_bone_side_check, false,
          "In the whole-model phase, the weights that skin the sources pass the runner's "
          "bone-side check first (as posetransfer-server's --bone_side_check), so the "
          "refiner learns from the coarse meshes a runner makes. Needs --steps.");
ABSL_FLAG(int, facing_check, -1,
          "1 = a front/back check of the facing estimate (a head on the detector's feature "
          "that turns a mesh round when it rejects its facing), 0 = none (-1 = the preset's).");
ABSL_FLAG(std::string, init_from, "",
          "Start from the parameters of this published model version (ROOT/NAME/VERSION); "
          "parameters it lacks, e.g. a new stage's, start fresh.");
ABSL_FLAG(double, max_tilt, -1,
          "Tilt each training mesh about a random horizontal axis by up to this many degrees "
          "(bodies lying, swimming, crawling); 0 = upright.");
ABSL_FLAG(double, head_cut, -1,
          "Share of training identities read without their head (characters without one); "
          "0 = none.");
ABSL_FLAG(double, pitch_share, -1,
          "Share of training meshes pitched forwards or backwards about their own left-right "
          "axis (bodies lying, swimming, crawling, bending over); 0 = none.");
ABSL_FLAG(double, max_pitch, -1,
          "Largest angle in degrees of --pitch_share's pitch (each drawn from [-max, max]; "
          "the preset's is 90).");
ABSL_FLAG(double, lower_crop, -1,
          "Share of training identities read only below a random height (0.4-0.9 of it: "
          "bodies cut at the knees, waist or chest); 0 = none.");
ABSL_FLAG(double, extra_share, -1,
          "With --extra_data: the share of identity draws taken from the extra roots' "
          "identities (0-1); negative = every identity equally likely.");
ABSL_FLAG(double, surface_fraction, -1,
          "Override the share of training identities sampled on their surface instead of as "
          "a vertex subset.");
ABSL_FLAG(int, validation_pairs, -1,
          "Override the preset's number of validation pairs (0: none while training; the "
          "published version's PMD then reads one).");
ABSL_FLAG(int, batch, 0, "Override the preset's global batch (quadruples per step).");
ABSL_FLAG(double, learning_rate, -1, "Override the peak learning rate of the facing and label phases.");
ABSL_FLAG(double, whole_learning_rate, -1,
          "Override the whole-model phase's peak learning rate (0 = --learning_rate).");
ABSL_FLAG(double, spike_factor, -1,
          "Skip updates whose gradient norm is over this many times the recent median "
          "(0 = take every update).");
ABSL_FLAG(double, skin_weight, -1, "Override the skinning loss weight (ablations: 0).");
ABSL_FLAG(double, cycle_weight, -1, "Override the cycle loss weight (ablations: 0).");
ABSL_FLAG(double, self_weight, -1, "Override the self-reconstruction loss weight.");
ABSL_FLAG(double, labelled_self_weight, -1,
          "Weight of the self-reconstruction term made from the labelled keypoints (trains "
          "the skinning, twist and refinement networks without the detector's errors; the "
          "presets: 0).");
ABSL_FLAG(double, facing_weight, -1,
          "Override the facing loss weight (0 in a fine-tune with --init_from: the facing "
          "network stays as it was, but for AdamW's weight decay).");
ABSL_FLAG(int, world_size, 1, "Data-parallel ranks (or WORLD_SIZE).");
ABSL_FLAG(int, rank, 0, "This process's rank (or RANK).");
ABSL_FLAG(std::string, master_addr, "127.0.0.1", "Rank 0's address (or MASTER_ADDR).");
ABSL_FLAG(int, master_port, 29500, "Rank 0's rendezvous port (or MASTER_PORT).");

namespace {

// Sets the flags named in the --config file (found in argv before parsing), so that the
// command line, parsed afterwards, overrides them.
absl::Status ApplyConfigFile(int argc, char** argv) {
  std::string path;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (absl::StartsWith(arg, "--config=")) path = arg.substr(9);
    if (arg == "--config" && i + 1 < argc) path = argv[i + 1];
  }
  if (path.empty()) return absl::OkStatus();
  absl::StatusOr<std::string> text = posetransfer::pipeline::ReadFileBytes(path, 1 << 20);
  if (!text.ok()) return text.status();
  const nlohmann::json settings = nlohmann::json::parse(*text, nullptr, /*allow_exceptions=*/false);
  if (!settings.is_object()) return absl::InvalidArgumentError(absl::StrCat(path, ": not a JSON object"));
  for (const auto& [key, value] : settings.items()) {
    absl::CommandLineFlag* flag = key == "config" ? nullptr : absl::FindCommandLineFlag(key);
    if (flag == nullptr) return absl::InvalidArgumentError(absl::StrCat(path, ": unknown setting '", key, "'"));
    std::string as_text, error;
    if (value.is_string()) {
      as_text = value.get<std::string>();
    } else if (value.is_number() || value.is_boolean()) {
      as_text = value.dump();
    } else {
      return absl::InvalidArgumentError(absl::StrCat(path, ": '", key, "' must be a string, number or boolean"));
    }
    if (!flag->ParseFrom(as_text, &error)) {
      return absl::InvalidArgumentError(absl::StrCat(path, ": '", key, "': ", error));
    }
  }
  return absl::OkStatus();
}

}  // namespace

int main(int argc, char** argv) {
  absl::SetProgramUsageMessage("Trains and publishes a pose-transfer model.");
  if (const absl::Status s = ApplyConfigFile(argc, argv); !s.ok()) {
    std::fprintf(stderr, "posetransfer-train: --config %s\n", std::string(s.message()).c_str());
    return 2;
  }
  absl::ParseCommandLine(argc, argv);
  auto config = posetransfer::pipeline::PresetConfig(absl::GetFlag(FLAGS_preset));
  if (!config.ok()) {
    std::fprintf(stderr, "posetransfer-train: %s\n", config.status().ToString().c_str());
    return 2;
  }
  config->data = absl::GetFlag(FLAGS_data);
  config->extra_data = absl::StrSplit(absl::GetFlag(FLAGS_extra_data), ',', absl::SkipEmpty());
  config->species = absl::GetFlag(FLAGS_species);
  config->model_root = absl::GetFlag(FLAGS_model_root);
  config->name = absl::GetFlag(FLAGS_name);
  config->work_dir = absl::GetFlag(FLAGS_work_dir);
  config->seed = absl::GetFlag(FLAGS_seed);
  config->threads = absl::GetFlag(FLAGS_threads);
  if (absl::GetFlag(FLAGS_facing_steps) >= 0) config->facing_steps = absl::GetFlag(FLAGS_facing_steps);
  if (absl::GetFlag(FLAGS_label_steps) >= 0) {
    config->label_steps = absl::GetFlag(FLAGS_label_steps);
  }
  if (absl::GetFlag(FLAGS_steps) >= 0) config->steps = absl::GetFlag(FLAGS_steps);
  if (absl::GetFlag(FLAGS_crop_steps) >= 0) config->crop_steps = absl::GetFlag(FLAGS_crop_steps);
  if (absl::GetFlag(FLAGS_crop_rounds) >= 0) config->loss.crop_rounds = absl::GetFlag(FLAGS_crop_rounds);
  if (absl::GetFlag(FLAGS_batch) > 0) config->batch = absl::GetFlag(FLAGS_batch);
  if (absl::GetFlag(FLAGS_validation_pairs) >= 0) {
    config->validation_pairs = absl::GetFlag(FLAGS_validation_pairs);
  }
  if (absl::GetFlag(FLAGS_facing_points) > 0)
    config->net.facing_points = absl::GetFlag(FLAGS_facing_points);
  if (absl::GetFlag(FLAGS_surface_samples) >= 0) {
    config->net.surface_samples = absl::GetFlag(FLAGS_surface_samples);
  }
  if (absl::GetFlag(FLAGS_surface_fraction) >= 0) {
    config->augment.surface_fraction = absl::GetFlag(FLAGS_surface_fraction);
  }
  if (absl::GetFlag(FLAGS_freeze_detector)) config->freeze_detector = true;
  if (absl::GetFlag(FLAGS_runner_keypoints)) config->loss.runner_keypoints = true;
  if (absl::GetFlag(FLAGS_train_bone_side_check)) config->loss.bone_side_check = true;
  if (absl::GetFlag(FLAGS_keypoint_refinement) >= 0) {
    config->net.keypoint_refinement = absl::GetFlag(FLAGS_keypoint_refinement) > 0;
  }
  if (absl::GetFlag(FLAGS_keypoint_context_layers) >= 0) {
    config->net.keypoint_context_layers = absl::GetFlag(FLAGS_keypoint_context_layers);
  }
  if (absl::GetFlag(FLAGS_keypoint_crops) >= 0) {
    config->net.keypoint_crops = absl::GetFlag(FLAGS_keypoint_crops) > 0;
  }
  if (absl::GetFlag(FLAGS_facing_check) >= 0) {
    config->net.facing_check = absl::GetFlag(FLAGS_facing_check) > 0;
  }
  config->init_from = absl::GetFlag(FLAGS_init_from);
  if (absl::GetFlag(FLAGS_max_tilt) >= 0) config->augment.max_tilt_degrees = absl::GetFlag(FLAGS_max_tilt);
  if (absl::GetFlag(FLAGS_head_cut) >= 0) config->augment.head_cut = absl::GetFlag(FLAGS_head_cut);
  if (absl::GetFlag(FLAGS_lower_crop) >= 0) config->augment.lower_crop = absl::GetFlag(FLAGS_lower_crop);
  if (absl::GetFlag(FLAGS_pitch_share) >= 0) config->augment.pitch_share = absl::GetFlag(FLAGS_pitch_share);
  if (absl::GetFlag(FLAGS_max_pitch) >= 0) {
    config->augment.max_pitch_degrees = absl::GetFlag(FLAGS_max_pitch);
  }
  if (absl::GetFlag(FLAGS_extra_share) >= 0) config->augment.extra_share = absl::GetFlag(FLAGS_extra_share);
  if (absl::GetFlag(FLAGS_facing_neighbours) > 0) {
    config->net.facing_neighbours = absl::GetFlag(FLAGS_facing_neighbours);
  }
  // Unset (-1) leaves the preset's value; bad ones are refused by Validate.
  for (auto [flag, value] : {std::pair{&FLAGS_skin_weight, &config->loss.skin},
                             {&FLAGS_cycle_weight, &config->loss.cycle},
                             {&FLAGS_self_weight, &config->loss.self},
                             {&FLAGS_labelled_self_weight, &config->loss.labelled_self},
                             {&FLAGS_facing_weight, &config->loss.facing},
                             {&FLAGS_crop_noise, &config->loss.crop_noise},
                             {&FLAGS_crop_detected_share, &config->loss.crop_detected_share},
                             {&FLAGS_learning_rate, &config->learning_rate},
                             {&FLAGS_whole_learning_rate, &config->whole_learning_rate},
                             {&FLAGS_spike_factor, &config->spike_factor}}) {
    if (absl::GetFlag(*flag) >= 0) *value = absl::GetFlag(*flag);
  }
  config->distributed.world_size = absl::GetFlag(FLAGS_world_size);
  config->distributed.rank = absl::GetFlag(FLAGS_rank);
  config->distributed.master_addr = absl::GetFlag(FLAGS_master_addr);
  config->distributed.master_port = absl::GetFlag(FLAGS_master_port);
  config->distributed.OverrideFromEnvironment();
  if (const absl::Status s = config->Validate(); !s.ok()) {
    std::fprintf(stderr, "posetransfer-train: %s\n", s.ToString().c_str());
    return 2;
  }
  const auto published = posetransfer::pipeline::Train(*config, [](const std::string& line) {
    std::printf("%s\n", line.c_str());
    std::fflush(stdout);
  });
  if (!published.ok()) {
    std::fprintf(stderr, "posetransfer-train: %s\n", published.status().ToString().c_str());
    return 1;
  }
  return 0;
}
