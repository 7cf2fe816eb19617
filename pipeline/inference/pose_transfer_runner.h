// Inference: meshes in, deformed source + skinning weights + keypoints + joint rotations
// out. Runs the networks at full resolution under NoGradGuard with an explicit thread
// count; no exception crosses this interface, and nothing here includes LibTorch.
//
// IMPORTANT: a runner is safe to use from many threads at once (the networks only read
// their weights); the LibTorch thread count and the C library's heap settings
// (KeepFreedMemoryForReuse) are process-wide and set by Load().
#ifndef POSETRANSFER_PIPELINE_INFERENCE_POSE_TRANSFER_RUNNER_H_
#define POSETRANSFER_PIPELINE_INFERENCE_POSE_TRANSFER_RUNNER_H_

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "pipeline/codec/vertex_attribute.h"
#include "pipeline/data/mesh_record.h"
#include "pipeline/geometry/canonical_frame.h"
#include "pipeline/geometry/mesh.h"
#include "pipeline/inference/given_rig.h"

namespace posetransfer::pipeline {

/// The most RunnerOptions::keypoint_readings and ::keypoint_subsets.
inline constexpr int kMaxKeypointReadings = 8;
inline constexpr int kMaxKeypointSubsets = 4;

/// The keypoint subsets a model of skeleton `tree` reads unless told otherwise: 2 for
/// humanoid-24 (its real characters gain; see docs/learned-pipeline.md),
/// 1 for others (the quadruped list loses).
int DefaultKeypointSubsets(const std::string& tree);

struct RunnerOptions {
  /// Intra-op threads for LibTorch; 0 = UsableCpuCount() (affinity mask and cgroup quota).
  int threads = 0;
  /// Meshes larger than this are refused (ResourceExhausted).
  MeshLimits limits;
  /// The keypoint detector also reads each mesh's mirror image and averages both answers
  /// (PoseTransferNetImpl::set_mirror_keypoints): more accurate, and a second detector
  /// pass per mesh (docs/learned-pipeline.md has both).
  bool mirror_keypoints = false;
  /// Sets of surface samples the keypoint detector reads of each mesh (1 to
  /// kMaxKeypointReadings), its answers averaged (PoseTransferNetImpl::set_keypoint_readings):
  /// a detector pass per set. docs/learned-pipeline.md has what they gain and cost.
  int keypoint_readings = 1;
  /// The detector reads each set of samples as this many interleaved subsets (1 to
  /// kMaxKeypointSubsets; PoseTransferNetImpl::set_keypoint_subsets), its answers
  /// averaged: at about the cost of one whole reading, keypoints that carry over to real
  /// characters better. -1: the model's default, DefaultKeypointSubsets. The docs have
  /// what they gain and cost.
  int keypoint_subsets = -1;
  /// Rounds of joint placement from skinning weights after detection (0 = none, at most
  /// 8; see pipeline/model/joint_placement.h): the limbs' far joints (knees, ankles, feet,
  /// elbows, wrists, hands and a quadruped's legs) move to where the weights pass from
  /// bone to bone. Each round runs the skinning network once on 1,024 of the mesh's
  /// points, targets' too. -1: the default (2); the docs have what it gains and costs.
  int joint_placement_rounds = -1;
  /// Rounds of the crop refiner after detection and joint placement, for models that
  /// have one (PoseTransferNetImpl::CropRefinedKeypoints; others ignore it): each corrects
  /// every detected keypoint from the mesh's dense surface samples nearest to it. 0 =
  /// none, at most kMaxKeypointCropRounds; -1: the default (kDefaultKeypointCropRounds, 2).
  int keypoint_crop_rounds = -1;
  /// An estimated facing is turned round where the facing network finds the opposite
  /// plausible and the detector's votes are clearly sharper from that side
  /// (PoseTransferNetImpl::set_facing_vote_check, TurnByVotes; models with the learned
  /// front/back check keep its answer). Four extra detector readings, for the meshes whose
  /// opposite facing holds at least kFacingOppositeRatio of the estimate's probability only.
  bool facing_vote_check = true;
  /// Where the target's estimated facing may be a half turn off (the vote check's gate),
  /// a transfer also reads the target turned round and keeps that reading if the source
  /// posed by it lies closer over the target's surface by enough to outweigh the facing
  /// network's and the vote check's odds (PoseTransferNetImpl::set_facing_overlay_check,
  /// pipeline/model/facing_overlay.h). A second target analysis and two more poses, for
  /// those transfers only.
  bool facing_overlay_check = true;
  /// The twist of a joint above a hinge (hips above knees, shoulders above elbows) or
  /// between two side joints (the chest between its collars) comes from the skeleton
  /// where it shows it clearly (a bend of over about 24 degrees), not from the twist
  /// network alone (PoseTransferNetImpl::set_skeleton_twist, TwistReferences).
  bool skeleton_twist = true;
  /// A source's skinning weights on a bone that lies outside the surface around their
  /// vertex are dropped and the rest renormalised (pipeline/model/bone_side_check.h,
  /// PoseTransferNetImpl::set_bone_side_check): they come from a posed source whose parts
  /// touch. About 3 ms of a 6,710-vertex source's analysis.
  bool bone_side_check = true;
  /// Steps of the surface fit (pipeline/model/surface_fit.h) in transfers that do not ask
  /// for a number (TransferOptions::fit_steps = -1), by models that take the fit
  /// (humanoid; others never fit): -1 = the default (kDefaultSurfaceFitSteps, 1), 0 =
  /// none, at most kMaxSurfaceFitSteps (200). A target whose keypoints were given keeps
  /// them unless the transfer asks for steps. The docs have what a step gains and costs.
  int fit_steps = -1;
};

/// InvalidArgument for options a runner cannot take (keypoint_readings,
/// keypoint_subsets, joint_placement_rounds, keypoint_crop_rounds or fit_steps out of
/// range), naming the option.
absl::Status ValidateRunnerOptions(const RunnerOptions& options);

struct TransferOptions {
  /// Keep the source's global orientation instead of taking the target's.
  bool keep_source_orientation = false;
  /// Steps of the surface fit (0 = none, up to kMaxSurfaceFitSteps = 200; see
  /// pipeline/model/surface_fit.h): the target's keypoints are moved so that the result
  /// overlays the target's surface. About 10 ms a step here; docs/learned-pipeline.md has what it
  /// gains. -1: the runner's default (RunnerOptions::fit_steps). Humanoid models only:
  /// others refuse a positive number (see Transfer) and take -1 as none.
  int fit_steps = -1;
};

/// Whether a model of skeleton `tree` (e.g. "humanoid-24") takes `options`:
/// InvalidArgument for fit_steps out of range (below -1 or over kMaxSurfaceFitSteps),
/// FailedPrecondition for positive fit_steps with a tree other than humanoid-24 (the fit
/// makes quadruped results worse).
absl::Status ValidateTransferOptions(const TransferOptions& options, const std::string& tree);

/// What an analysis is for. A source needs the per-point encoding and skinning weights;
/// a target only its keypoints and twists (about half the cost of a source's analysis).
enum class AnalysisRole {
  kSource,  // can be the source or the target of a transfer
  kTarget,  // can only be a target; AnalysisResult::weights is empty
};

/// One mesh as the networks see it: its canonical frame, keypoints, twists, features and
/// skinning weights. Immutable once made, so one analysis can serve many transfers
/// (a motion, or a cache of repeated sources) from several threads.
class MeshAnalysisHandle;

/// Which way an analysed character faces, and how sure the model is of it. A facing a
/// half turn off is the costliest error a transfer makes (the result is posed from behind),
/// and a client that knows the mesh's forward axis avoids it (MeshOrientation::forward).
struct FacingReport {
  enum class Origin {
    kGiven,          // MeshOrientation::forward
    kFromKeypoints,  // the given keypoints' hips (or spine, for quadrupeds)
    kEstimated,      // the facing network, and the vote check where it ran
  };
  Origin origin = Origin::kEstimated;
  /// Unit vector in the mesh's own frame, perpendicular to its up axis: where the
  /// character's front points.
  Eigen::Vector3d forward = Eigen::Vector3d::UnitZ();
  /// For kEstimated: the facing network's probability within one yaw bin (22.5 degrees)
  /// of `forward`'s bin, and of the opposite bin. `opposite` above `probability` means the
  /// vote check (or a model's learned front/back check) turned the network's estimate
  /// round. 1 and 0 otherwise.
  double probability = 1.0;
  double opposite = 0.0;
};

struct AnalysisResult {
  std::shared_ptr<const MeshAnalysisHandle> analysis;
  Keypoints keypoints;      // K by 3, the mesh's own frame and units
  AttributeValues weights;  // #V by K, rows sum to 1, column k = bone of joint k (0 by 0
                            // for AnalysisRole::kTarget)
  FacingReport facing;
};

struct RunnerResult {
  Vertices V;                // #V_source by 3, the source's frame, units and vertex order
  AttributeValues weights;   // #V_source by K, rows sum to 1
  /// K by 3, each mesh's frame. The target's are those the transfer used: after the
  /// surface fit where it made one (TransferOptions::fit_steps).
  Keypoints source_keypoints, target_keypoints, result_keypoints;
  /// Per-joint rotations L_j (local) and G_j (global), in the canonical +Y-up frame.
  std::vector<Eigen::Matrix3d> local_rotations, global_rotations;
  /// The facing the target was read with: its analysis's (AnalysisResult::facing), or
  /// that turned round where the overlay check turned it (RunnerOptions).
  FacingReport target_facing;
};

class PoseTransferRunner {
 public:
  /// Loads a model version directory (see model_repository.h). NotFound / DataLoss /
  /// FailedPrecondition as LoadModelVersion; InvalidArgument as ValidateRunnerOptions.
  static absl::StatusOr<std::unique_ptr<PoseTransferRunner>> Load(const std::string& directory,
                                                                  const RunnerOptions& options);
  ~PoseTransferRunner();
  PoseTransferRunner(const PoseTransferRunner&) = delete;
  PoseTransferRunner& operator=(const PoseTransferRunner&) = delete;

  /// Keypoints and (for a source) skinning weights of `mesh` (its up axis and, when
  /// known, the axis it faces: then the facing is not estimated). InvalidArgument /
  /// ResourceExhausted for meshes that fail Validate() or a forward axis not perpendicular
  /// to up, Internal if the networks fail.
  /// `keypoints` (K by 3, the mesh's frame and units, joint_names() order), when given, are
  /// the mesh's joints as its rig has them: they replace the detected keypoints (and, unless
  /// the orientation says it, the facing estimate). InvalidArgument unless they are K
  /// finite rows (ValidateGivenKeypoints).
  /// `weights` (#V by K, joint_names() order), when given for a source, are its rig's
  /// skinning weights: they replace the skinning network's in the result and in transfers
  /// (joint placement still reads the network's). InvalidArgument for a target, or
  /// unless they are #V rows of K finite, non-negative values each summing to 1 (within
  /// kGivenWeightsSumTolerance; each row is renormalised).
  absl::StatusOr<AnalysisResult> Analyze(const Mesh& mesh, const MeshOrientation& orientation,
                                         AnalysisRole role = AnalysisRole::kSource,
                                         const Keypoints* keypoints = nullptr,
                                         const AttributeValues* weights = nullptr) const;

  /// The analysed source in the analysed target's pose (both from this runner).
  /// FailedPrecondition if `source` was analysed as AnalysisRole::kTarget; the errors of
  /// ValidateTransferOptions for this runner's tree().
  absl::StatusOr<RunnerResult> Transfer(const MeshAnalysisHandle& source,
                                        const MeshAnalysisHandle& target,
                                        const TransferOptions& options) const;

  /// Analyze both (in the same `orientation`), then Transfer.
  absl::StatusOr<RunnerResult> Transfer(const Mesh& source, const Mesh& target,
                                        const TransferOptions& options,
                                        const MeshOrientation& orientation = {}) const;

  /// The skeleton's name (e.g. "humanoid-24") and joint names in column order.
  const std::string& tree() const;
  const std::vector<std::string>& joint_names() const;
  /// Parent of each joint (index into joint_names), -1 for the root.
  const std::vector<int>& joint_parents() const;
  const std::string& manifest_json() const;

 private:
  struct State;
  explicit PoseTransferRunner(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_INFERENCE_POSE_TRANSFER_RUNNER_H_
