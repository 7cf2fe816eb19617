// posetransfer-train's loop: AdamW with a multi-step decay over the weak losses, CSV
// log, resumable checkpoints, validation PMD on held-out identities, a loss-curve PNG and
// publication of the result into the model repository.
#ifndef POSETRANSFER_PIPELINE_TRAIN_TRAINER_H_
#define POSETRANSFER_PIPELINE_TRAIN_TRAINER_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "pipeline/model/model_repository.h"
#include "pipeline/model/pose_transfer_net.h"
#include "pipeline/train/gradient_all_reduce.h"
#include "pipeline/train/losses.h"
#include "pipeline/train/training_set.h"

namespace posetransfer::pipeline {

struct TrainConfig {
  std::string preset = "default";
  std::string data;               // posetransfer-synth root
  /// More training identities: roots whose train/ folders hold mesh records of the same
  /// tree (e.g. posetransfer-zeroad train); validation stays on `data`'s lists.
  std::vector<std::string> extra_data;
  std::string species = "humanoid";
  std::string model_root = "models";
  std::string name;               // model name; defaults to the species
  std::string work_dir;           // checkpoints, CSV, PNG; defaults to work/<name>
  /// Three phases, each with its own learning-rate decay (LearningRate): `facing_steps`
  /// train only the facing network (on the 4 x batch meshes of each batch),
  /// `label_steps` the terms that compare with labels only (ComputeLabelLosses: facing,
  /// keypoints, GMM skinning; no transfers), `steps` the whole model. Any may be 0 (e.g.
  /// a label-only fine-tune with `init_from`), all together at least 1.
  int64_t facing_steps = 0;
  int64_t label_steps = 0;
  int64_t steps = 1000;
  /// A fourth phase, after the others: only the crop refiner (net.keypoint_crops) trains
  /// (ComputeCropLosses), every other parameter stays exactly as it starts. Needs
  /// net.keypoint_crops and facing_steps = label_steps = steps = 0: a run of its own,
  /// e.g. from `init_from`, so the detector it corrects is the one it was trained beside.
  int64_t crop_steps = 0;
  /// Quadruples per step over all ranks (each rank takes batch / world_size of them).
  int batch = 4;
  int points = 1024;
  /// Each step draws its point count uniformly from [min_points, points] (0: always
  /// `points`), so the detector sees sparse (low-poly) and dense samplings.
  int min_points = 0;
  double learning_rate = 1e-3;
  /// The whole-model phase's peak learning rate (0: learning_rate). That phase fine-tunes
  /// networks the earlier phases have converged; restarting them at a high rate can make
  /// the run diverge.
  double whole_learning_rate = 0;
  /// Updates whose gradient norm (before clipping) is more than spike_factor x the median
  /// of the last 100 steps' norms in the same phase are skipped (GradientSpikeGuard);
  /// 0 takes every update.
  double spike_factor = 0;
  double weight_decay = 1e-4;
  int log_every = 10;
  int checkpoint_every = 100;
  int validate_every = 500;
  /// Held-out pairs the PMD is validated on every validate_every whole-model steps; 0
  /// validates none while training, and the published version's PMD reads one.
  int validation_pairs = 16;
  uint64_t seed = 1;
  int threads = 0;
  PoseTransferNetOptions net;
  /// A published model version (ROOT/NAME/VERSION) whose parameters start a fresh run:
  /// every parameter of the same name is copied (their shapes must agree); the others,
  /// e.g. those of a new refinement stage, keep their initialisation. Empty = all
  /// initialised. A resumed run ignores it (its checkpoint already holds the weights).
  std::string init_from;
  /// Train only what follows the keypoints (the skinning, twist and refinement networks
  /// and their point encoder): the facing network's and the keypoint detector's own
  /// parameters stay exactly as they start (no gradient, no weight decay), e.g. a
  /// fine-tune of `init_from` that must not change how a mesh is read. Needs
  /// facing_steps = 0, and label_steps = 0 unless loss.skin > 0.
  bool freeze_detector = false;
  LossWeights loss;
  AugmentOptions augment;
  /// Data-parallel ranks (not part of the model's configuration: W ranks train the same
  /// model as one process). IMPORTANT: ranks share work_dir; only rank 0 writes to it,
  /// logs, validates and publishes.
  DistributedOptions distributed;

  /// InvalidArgument naming the first bad field.
  absl::Status Validate() const;
  /// The whole configuration as a JSON object (stored in checkpoints and manifests).
  std::string ToJson() const;
};

/// "quick" (under 3 minutes here, used by tests) or "default" (a shipped model, at most
/// 90 minutes here); NotFound for other names.
absl::StatusOr<TrainConfig> PresetConfig(const std::string& preset);

/// The learning rate of (0-based) `step`: the phase's peak rate (`learning_rate`, or
/// `whole_learning_rate` in the whole-model phase when set) x 0.3 at 50, 70, 85 and 95% of
/// the phase (facing, keypoint, whole model, crop) the step is in.
double LearningRate(const TrainConfig& config, int64_t step);

/// The copy of the checkpoint Train keeps where a phase ends at `step` (facing_steps and
/// facing_steps + label_steps): WORK_DIR/checkpoint_step<step>.pt.
std::string PhaseCheckpointPath(const std::string& work_dir, int64_t step);

/// Trains (resuming from work_dir/checkpoint.pt when it exists and matches the
/// configuration in everything but the step budgets, learning rates and spike_factor),
/// then publishes a version (rank 0; other ranks return version 0 and an empty directory).
/// `progress` gets one line per log step and per skipped update. log.csv has one row per
/// log step; its grad_norm column is the gradient norm before clipping to 1, its skipped
/// column the number of updates skipped since the previous row.
absl::StatusOr<PublishedModel> Train(const TrainConfig& config,
                                     const std::function<void(const std::string&)>& progress);

/// The posetransfer-train command line that reproduces `config`: preset, data, species,
/// name and seed, plus every flag-settable value that differs from the preset.
std::string TrainCommand(const TrainConfig& config);

/// Copies into `net` every parameter of the published model version at `directory` that
/// has the same name (TrainConfig::init_from) and returns a line saying how many it copied
/// and which parameters are new. InvalidArgument where the trees or a parameter's shape
/// differ; LoadModelVersion's errors where the version cannot be read.
absl::StatusOr<std::string> CopyParametersFrom(PoseTransferNet& net, const std::string& directory);

/// How well `net` estimates the facing of held-out meshes: the sources and targets of
/// the first `count` pairs of ROOT/test/LIST.json, canonicalised as a client's mesh
/// (full resolution, +Y up), the facing estimate the analysis uses when no forward axis
/// is given (MeshAnalysis::facing, eval mode) compared with the labelled joints' facing
/// (FacingFromJoints). Meaningful from the facing warm-up on.
struct FacingValidation {
  int meshes = 0;
  double mean_error_deg = 0;   // mean absolute yaw error, degrees
  double turned_fraction = 0;  // share of meshes more than 90 degrees off
};
absl::StatusOr<FacingValidation> ValidateFacing(PoseTransferNet& net, const std::string& root,
                                                const std::string& list, int count);

/// Mean PMD (x1e-4) of `net` over the first `count` pairs of ROOT/test/LIST.json at full
/// resolution.
absl::StatusOr<double> ValidationPmd(PoseTransferNet& net, const std::string& root,
                                     const std::string& list, int count);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_TRAIN_TRAINER_H_
