// posetransfer-train: trains a pose-transfer model on the procedural data set and
// publishes it into a model repository.
//
//   posetransfer-train --data out/demo/data --species humanoid --preset default
//                      [--model_root models] [--name humanoid] [--steps N] [--seed N]
// Killed runs resume from WORK_DIR/checkpoint.pt when started again with the same flags.
#include <cstdio>
#include <string>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/flags/usage.h"
#include "pipeline/train/trainer.h"

ABSL_FLAG(std::string, data, "", "posetransfer-synth data set (required).");
ABSL_FLAG(std::string, species, "humanoid", "humanoid or quadruped.");
ABSL_FLAG(std::string, preset, "default", "quick (minutes, for tests) or default.");
ABSL_FLAG(std::string, model_root, "models", "Model repository root to publish into.");
ABSL_FLAG(std::string, name, "", "Model name (default: the species).");
ABSL_FLAG(std::string, work_dir, "", "Checkpoints and logs (default: work/NAME).");
ABSL_FLAG(int64_t, steps, 0, "Override the preset's number of steps.");
ABSL_FLAG(uint64_t, seed, 1, "Seed of initialisation and sampling.");
ABSL_FLAG(int, threads, 0, "LibTorch threads; 0 = all cores.");

int main(int argc, char** argv) {
  absl::SetProgramUsageMessage("Trains and publishes a pose-transfer model.");
  absl::ParseCommandLine(argc, argv);
  auto config = posetransfer::pipeline::PresetConfig(absl::GetFlag(FLAGS_preset));
  if (!config.ok()) {
    std::fprintf(stderr, "posetransfer-train: %s\n", config.status().ToString().c_str());
    return 2;
  }
  config->data = absl::GetFlag(FLAGS_data);
  config->species = absl::GetFlag(FLAGS_species);
  config->model_root = absl::GetFlag(FLAGS_model_root);
  config->name = absl::GetFlag(FLAGS_name);
  config->work_dir = absl::GetFlag(FLAGS_work_dir);
  config->seed = absl::GetFlag(FLAGS_seed);
  config->threads = absl::GetFlag(FLAGS_threads);
  if (absl::GetFlag(FLAGS_steps) > 0) {
    const double scale = static_cast<double>(absl::GetFlag(FLAGS_steps)) / config->steps;
    config->steps = absl::GetFlag(FLAGS_steps);
    for (int64_t& m : config->milestones) m = static_cast<int64_t>(m * scale);
  }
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
