// The four learned parts of DESIGN.md §2, as one LibTorch module whose submodule names are
// the checkpoint keys. Every layer is per point, a global max-pool or a per-mesh MLP:
// nothing depends on vertex count or order.
//
// Inputs are canonical point sets (B, N, 3): centred on the bounding box, unit largest
// side, +Y up (pipeline/geometry/canonical_frame.h).
#ifndef POSETRANSFER_PIPELINE_MODEL_POSE_TRANSFER_NET_H_
#define POSETRANSFER_PIPELINE_MODEL_POSE_TRANSFER_NET_H_

#include <string>
#include <utility>
#include <vector>

#include <torch/nn.h>

#include "absl/status/status.h"

#include "pipeline/skeleton/kinematic_tree.h"

namespace posetransfer::pipeline {

struct PoseTransferNetOptions {
  /// Per-point feature width of the encoder's first stage.
  int local_width = 64;
  /// Width of the max-pooled global feature.
  int global_width = 256;
  /// Hidden width of every head.
  int hidden_width = 128;
  /// Neighbours of the keypoint detector's edge features (its own encoder over up to
  /// kKeypointPoints points: max over the k nearest of an MLP of (p, q - p)). 0 = the
  /// detector reads the shared per-point encoder (the format of models without it).
  int keypoint_neighbours = 16;
  /// Context layers of the detector's edge encoder (DGCNN-style, each over every voter's
  /// keypoint_neighbours nearest in feature space: max over them of an MLP of (f, g - f,
  /// q - p), added to the features, its last layer starting at zero so a model given more
  /// layers starts as it was). They widen what a voter sees past its own patch of surface.
  /// 0 = none (models made before this option); needs keypoint_neighbours > 0.
  int keypoint_context_layers = 0;
  /// Points (evenly spaced in input order) and neighbours of the facing network's edge
  /// features (also the values of models made before these were options).
  int facing_points = 256;
  int facing_neighbours = 8;
  /// Points spread evenly over a client's mesh (SurfaceSamples) that the facing network
  /// and the keypoint detector read instead of its vertices, whose density varies from
  /// mesh to mesh; 0 = the vertices (models made before this option).
  int surface_samples = 1024;
  /// A second detector stage: every point, given its offsets to the first stage's
  /// keypoints, votes a correction of each (a cascade; its last layer starts at zero, so
  /// it starts as the identity). false = one stage (models made before this option).
  bool keypoint_refinement = false;
  /// A front/back check (needs the detector's own encoder): a head on the detector's
  /// global feature of the mesh turned by its facing scores whether that mesh faces +Z
  /// or -Z (turned round). Outside training, a mesh whose estimated facing it rejects is
  /// turned round before its keypoints are detected (see Analyze). It reads the feature
  /// detached, so it leaves the detector's training as it was. false = none (models made
  /// before this option).
  bool facing_check = false;
  /// A crop refiner (CropRefinedKeypoints): each keypoint corrected from the dense surface
  /// samples nearest to it (kCropPoints of kCropSamples, and as many of kCropWideSamples),
  /// read close up in the frame facing +Z, with the other keypoints' offsets; its last
  /// layer starts at zero, so it starts as the identity. false = none (models made before
  /// this option).
  bool keypoint_crops = false;

  /// InvalidArgument naming the first bad value.
  absl::Status Validate() const;
};

/// What the networks see of one mesh; every tensor is in that mesh's canonical frame.
struct MeshAnalysis {
  at::Tensor points;     // (B, N, 3)
  at::Tensor local;      // (B, N, local_width) per-point features
  at::Tensor global;     // (B, global_width), max-pooled over up to kPooledPoints points
  at::Tensor keypoints;  // (B, K, 3) the tree's joints
  at::Tensor coarse_keypoints;  // (B, K, 3) the first stage's, where keypoint_refinement
                                // (else undefined)
  at::Tensor twist;      // (B, K, 2) (cos, sin) of each joint's twist from the reference
  at::Tensor twist_global;  // (B, global_width) the global feature `twist` was read from
  at::Tensor facing;         // (B, 2) predicted (cos, sin) of the facing yaw about +Y
  at::Tensor facing_logits;  // (B, kFacingBins) scores of yaw bins (bin b centred at
                             // -pi + (b + 0.5) * 2 pi / kFacingBins)
  at::Tensor facing_check;   // (B,) logit that the points turned by `facing` face +Z
                             // (where options().facing_check; else undefined). When
                             // the check turned an estimate round, `facing` is the
                             // turned one and facing_logits the facing network's.
  at::Tensor facing_vote_gain;  // (B,) FacingVoteGain at `facing` (after any turn) where
                                // the vote check read the mesh (else undefined)
};

/// Facing is classified into yaw bins (a front/back ambiguity then shows as two peaks
/// instead of averaging to nothing, as a regressed (cos, sin) would).
inline constexpr int kFacingBins = 16;
/// The facing estimate outside training averages two opposite turns (front and back) of
/// up to kFacingSubsets disjoint point subsets (8 passes of the facing network); where
/// that answer is ambiguous (FacingIsAmbiguous: mostly front against back), it averages
/// all kFacingTurns turns instead (32 passes).
inline constexpr int64_t kFacingTurns = 8;  // even, divides kFacingBins
inline constexpr int64_t kFacingSubsets = 4;
/// An estimate is ambiguous when the probability within one bin of the bin opposite the
/// best is over kFacingOppositeRatio x that within one bin of the best, or the latter is
/// under kFacingMinConfidence.
inline constexpr double kFacingOppositeRatio = 0.05;
inline constexpr double kFacingMinConfidence = 0.5;
/// Rounds of joint placement from skinning weights an analysis makes unless told otherwise
/// (PoseTransferNetImpl::set_joint_placement_rounds).
inline constexpr int kDefaultJointPlacementRounds = 2;
/// Rounds of the crop refiner an analysis by a model with one makes unless told otherwise
/// (PoseTransferNetImpl::set_keypoint_crop_rounds), and the most a runner takes.
inline constexpr int kDefaultKeypointCropRounds = 2;
inline constexpr int kMaxKeypointCropRounds = 4;
/// Steps of the surface fit (pipeline/model/surface_fit.h) a transfer by a humanoid model
/// makes unless told otherwise (PoseTransferNetImpl::set_default_fit_steps). One step
/// gains on every list of docs/learned-pipeline.md and costs about 10 ms.
inline constexpr int kDefaultSurfaceFitSteps = 1;
/// The front/back check turns an estimated facing round when its logit is below this.
inline constexpr double kFacingCheckThreshold = 0.0;
/// The vote check (TurnByVotes): an estimated facing is turned round where
/// log(P(opposite) / P(estimate)) + kFacingVoteWeight x FacingVoteGain > 0, and only where
/// P(opposite) >= kFacingOppositeRatio x P(estimate) (elsewhere the detector does not run
/// the extra readings). P: the facing network's probability within one bin of each.
inline constexpr double kFacingVoteWeight = 12.0;
/// Points the keypoint detector's edge encoder sees (evenly spaced in input order).
inline constexpr int64_t kKeypointPoints = 1024;
/// Points whose per-point features the shared encoder's global feature max-pools (evenly
/// spaced in input order): as many as a training mesh has at most, so a large mesh's
/// global feature comes from as many points as in training, at a fraction of the cost.
inline constexpr int64_t kPooledPoints = 1024;
/// The crop refiner's dense surface samples of a mesh, the points each keypoint's crops
/// take (the nearest of all of them, and as many of the first kCropWideSamples evenly
/// spaced: a patch about four times as wide).
inline constexpr int64_t kCropSamples = 4096;
inline constexpr int64_t kCropWideSamples = 1024;
inline constexpr int64_t kCropPoints = 96;
static_assert(kFacingBins % kFacingTurns == 0 && kFacingTurns % 2 == 0);

class PoseTransferNetImpl : public torch::nn::Module {
 public:
  /// IMPORTANT: `tree` must outlive the module.
  PoseTransferNetImpl(const KinematicTree& tree, const PoseTransferNetOptions& options);

  /// Keypoint detector F^K and twist network F^phi on one point set (B, N, 3). A facing
  /// network first estimates the yaw about +Y the character faces (0 = +Z); the detector
  /// then runs on the points turned to face +Z, and its keypoints are turned back.
  /// `facing` (B, 2), when defined, replaces the estimate for that turn. In training (which
  /// feeds the labelled facing there) the estimate is still made and returned in
  /// MeshAnalysis::facing and ::facing_logits; outside training (eval()) it is skipped:
  /// ::facing is then `facing` and ::facing_logits undefined. Otherwise, outside training,
  /// the facing comes from FacingLogitsOverTurns.
  /// Without `encode_points` the per-point encoding (MeshAnalysis::local and ::global) is
  /// left undefined where the detector does not read it: such an analysis can be the
  /// target of a transfer but not its source (Skin and Refine read the encoding).
  /// `samples` (B, S, 3), when defined, are what the facing network and (when it has its
  /// own encoder) the keypoint detector read instead of `points`: SurfaceSamples of the
  /// mesh (options().surface_samples of them).
  /// `keypoints` (B, K, 3), when defined, are the mesh's joints in the frame of `points`
  /// (e.g. from its rig): they replace the detector's keypoints, which are then not
  /// computed, and the twist network reads them; without `facing` the facing is theirs
  /// (FacingFromJoints) instead of an estimate.
  /// With options().facing_check, MeshAnalysis::facing_check scores the facing used; outside
  /// training, an estimated facing whose check logit is under kFacingCheckThreshold is
  /// turned by pi (a given facing or one from given keypoints is kept). Without it, and
  /// with the detector's own encoder and set_facing_vote_check (the default), an estimated
  /// facing is turned by pi where TurnByVotes says so.
  MeshAnalysis Analyze(const at::Tensor& points, const at::Tensor& facing = at::Tensor(),
                       bool encode_points = true, const at::Tensor& samples = at::Tensor(),
                       const at::Tensor& keypoints = at::Tensor());

  /// Scores (B, kFacingBins) of the facing yaw bins of points (B, N, 3), from local
  /// k-NN geometry of up to options().facing_points of them (evenly spaced in input order).
  /// `neighbours` (B, M, k), when defined, are those points' nearest others (e.g. of the
  /// same points before a turn about +Y, which leaves them as they were).
  at::Tensor FacingLogits(const at::Tensor& points, const at::Tensor& neighbours = at::Tensor());

  /// The front/back check's logits (B,) for points (B, N, 3) turned by `facing` (B, 2):
  /// that the turned points face +Z. The detector's encoder runs without gradient (the
  /// check reads its feature detached, as in Analyze). Requires options().facing_check.
  at::Tensor FacingCheckLogits(const at::Tensor& points, const at::Tensor& facing);

  /// How much sharper the detector's votes are when it reads the points turned round: the
  /// mean over the joints of the entropy (nats) of each joint's vote weights over its
  /// voters (the first stage's soft-argmax) for `points` (B, N, 3) turned to face +Z by
  /// `facing` (B, 2), less that for the points turned by facing + pi, averaged over the
  /// plain and the mirror (x -> -x) reading of each. (B,); antisymmetric in `facing`.
  /// `samples` as in Analyze. Requires the detector's own encoder (keypoint_neighbours > 0).
  /// A detector trained on bodies seen from the front reads a body seen from behind less
  /// sharply, so a positive gain says the facing may be turned round (TurnByVotes).
  at::Tensor FacingVoteGain(const at::Tensor& points, const at::Tensor& facing,
                            const at::Tensor& samples = at::Tensor());

  /// Mean log-probabilities (B, kFacingBins) of FacingLogits over the points turned by
  /// multiples of 2 pi / kFacingTurns, each mapped back to the input's bins, and over up
  /// to kFacingSubsets interleaved subsets of facing_points points (as many as the N
  /// points hold): the estimate Analyze uses outside training (a test-time ensemble that
  /// makes the classifier's answer closer to rotation-equivariant and less dependent on
  /// which points it reads). The turns are 0 and pi, or all kFacingTurns for the meshes
  /// whose two-turn answer FacingIsAmbiguous.
  at::Tensor FacingLogitsOverTurns(const at::Tensor& points);
  /// The same mean over the given `turns` (indices t of turns by t 2 pi / kFacingTurns)
  /// for every mesh. (B, kFacingBins).
  at::Tensor FacingLogProbsOverTurns(const at::Tensor& points, const std::vector<int64_t>& turns);

  /// Skinning network F^S: weights (B, N, K), rows summing to 1 (softmax), column k for
  /// bone k (joint k -> its primary child).
  at::Tensor Skin(const MeshAnalysis& mesh);

  /// Twist network: (cos, sin) of each joint's twist (B, K, 2) from a mesh's global
  /// feature (B, global_width; MeshAnalysis::twist_global) and its keypoints (B, K, 3), as
  /// Analyze sets MeshAnalysis::twist.
  at::Tensor Twist(const at::Tensor& global, const at::Tensor& keypoints);

  /// `mesh` restricted to the kPooledPoints of its points (evenly spaced in input order)
  /// that its global feature pools: their per-point encoding (computed here where `mesh`
  /// has none, e.g. a target's analysis) and everything else as in `mesh`. What Skin
  /// reads of those points, at a fraction of the cost of a large mesh's.
  MeshAnalysis PooledSubset(const MeshAnalysis& mesh);

  /// Refinement F^R: offsets dV (B, N, 3) for the coarse LBS result `coarse` (B, N, 3)
  /// of `source`, with a mean of zero over the N points (a refinement deforms the mesh; it
  /// does not move it); the last layer starts at zero, so an untrained refiner is the
  /// identity.
  at::Tensor Refine(const MeshAnalysis& source, const at::Tensor& coarse);

  /// The crop refiner (options().keypoint_crops): keypoints (B, K, 3), each moved by an
  /// offset read from the kCropPoints of `dense` (B, S, 3; the mesh's dense surface
  /// samples, kCropSamples of them) nearest to it and as many of its first
  /// kCropWideSamples evenly spaced, all turned to face +Z by `facing` (B, 2), and from
  /// the other keypoints' offsets from it. Same frame as the inputs. No gradient flows
  /// through which points a crop takes.
  at::Tensor CropRefinedKeypoints(const at::Tensor& dense, const at::Tensor& keypoints,
                                  const at::Tensor& facing);

  /// Outside training the detector (with its own encoder, on a tree with MirrorJoints) also
  /// reads the mirror image of the points turned to face +Z (x -> -x) and averages both
  /// answers, left and right swapped back: more accurate keypoints for a second detector
  /// pass. Off by default; not part of the checkpoint. Set before sharing the module.
  void set_mirror_keypoints(bool on) { mirror_keypoints_ = on; }

  /// Outside training the detector (with its own encoder) reads `readings` (>= 1) sets of
  /// surface samples of a mesh, which Analyze's `samples` then holds one after the other
  /// (B, readings x S, 3), and averages its answers; the facing network and the checks
  /// read the first set. 1 by default; not part of the checkpoint. Set before sharing the
  /// module.
  void set_keypoint_readings(int readings) { keypoint_readings_ = readings; }
  int keypoint_readings() const { return keypoint_readings_; }

  /// Outside training the detector (with its own encoder) reads each reading as `subsets`
  /// (>= 1) interleaved subsets of the up to kKeypointPoints points it reads of it, each
  /// on its own (its own neighbours: a sparser mesh), and averages its answers; the twist
  /// network and the checks still read the whole. 1 by default; not part of the
  /// checkpoint. Set before sharing the module.
  void set_keypoint_subsets(int subsets) { keypoint_subsets_ = subsets; }

  /// Rounds of joint placement from skinning weights (pipeline/model/joint_placement.h)
  /// that an analysis outside training makes after detection (AnalyzeWithNetwork): 0 =
  /// none. Not part of the checkpoint. Set before sharing the module.
  void set_joint_placement_rounds(int rounds) { joint_placement_rounds_ = rounds; }
  int joint_placement_rounds() const { return joint_placement_rounds_; }

  /// Rounds of the crop refiner (options().keypoint_crops) that an analysis outside
  /// training makes after detection and joint placement (AnalyzeWithNetwork): 0 = none.
  /// Not part of the checkpoint. Set before sharing the module.
  void set_keypoint_crop_rounds(int rounds) { keypoint_crop_rounds_ = rounds; }
  int keypoint_crop_rounds() const { return keypoint_crop_rounds_; }

  /// Steps of the surface fit for transfers that do not ask for a number
  /// (TransferOptions::fit_steps = -1; AnalyzeWithNetwork's transfers), by models that
  /// take the fit (the runner decides which). Not part of the checkpoint. Set before
  /// sharing the module.
  void set_default_fit_steps(int steps) { default_fit_steps_ = steps; }
  int default_fit_steps() const { return default_fit_steps_; }

  /// Whether Analyze, outside training, turns an estimated facing round where the
  /// detector's votes say so (TurnByVotes; on by default). Not part of the checkpoint. Set
  /// before sharing the module.
  void set_facing_vote_check(bool on) { facing_vote_check_ = on; }

  /// Whether a transfer outside training may read its target turned round where the two
  /// meshes' estimated facings may be a half turn apart and the result overlays the
  /// target closer that way (pipeline/model/facing_overlay.h; AnalyzeWithNetwork's
  /// transfers; on by default). Not part of the checkpoint. Set before sharing the module.
  void set_facing_overlay_check(bool on) { facing_overlay_check_ = on; }
  bool facing_overlay_check() const { return facing_overlay_check_ && !is_training(); }

  /// Whether a source's skinning weights outside training go through the bone-side check
  /// (pipeline/model/bone_side_check.h; AnalyzeWithNetwork's sources; on by default). Not
  /// part of the checkpoint. Set before sharing the module.
  void set_bone_side_check(bool on) { bone_side_check_ = on; }
  bool bone_side_check() const { return bone_side_check_ && !is_training(); }

  /// Whether transfers outside training take the twist of a joint above a hinge (hips,
  /// shoulders) or between two side joints (the chest) from the skeleton where it shows
  /// it (pipeline/kinematics/twist_references.h; on by default). Not part of the
  /// checkpoint. Set before sharing the module.
  void set_skeleton_twist(bool on) { skeleton_twist_ = on; }
  /// InverseKinematicsOptions::twist_references for a transfer now: TwistReferences of
  /// the tree where set_skeleton_twist is on and the module is not training, else
  /// undefined.
  at::Tensor twist_references() const {
    return skeleton_twist_ && !is_training() ? twist_references_ : at::Tensor();
  }

  const KinematicTree& tree() const { return tree_; }
  const PoseTransferNetOptions& options() const { return options_; }

 private:
  const KinematicTree& tree_;
  PoseTransferNetOptions options_;
  struct KeypointInputs {
    at::Tensor points;    // (B, M, 3) the voters
    at::Tensor features;  // (B, M, local_width) per voter
    at::Tensor global;    // (B, global_width)
    at::Tensor neighbours;  // (B, M, k) each voter's nearest others (undefined without
                            // the detector's own encoder)
  };
  // What the detector reads of points (B, N, 3) already turned to face +Z, whose shared
  // per-point encoding is in `shared`; `neighbours`, when defined, are those of the
  // voters (e.g. from the mirror image's KeypointInputs).
  KeypointInputs KeypointFeatures(const at::Tensor& aligned, const MeshAnalysis& shared,
                                  const at::Tensor& neighbours = at::Tensor());
  // The detector's keypoints (B, K, 3) facing +Z, from what it reads of points turned to
  // face +Z, and the first stage's (undefined with one stage).
  std::pair<at::Tensor, at::Tensor> DetectAlignedKeypoints(const KeypointInputs& in);
  // Mean over the joints of the entropy of each joint's first-stage vote weights (B,).
  at::Tensor VoteEntropy(const KeypointInputs& in);
  // FacingVoteGain of the points the detector reads, already turned to face +Z
  // (`aligned`, whose KeypointFeatures are `in`).
  at::Tensor AlignedVoteGain(const at::Tensor& aligned, const MeshAnalysis& shared,
                             const KeypointInputs& in);
  const std::vector<int64_t> mirror_;  // MirrorJoints(tree_)
  bool mirror_keypoints_ = false;
  int keypoint_readings_ = 1;
  int keypoint_subsets_ = 1;
  int joint_placement_rounds_ = kDefaultJointPlacementRounds;
  int keypoint_crop_rounds_ = kDefaultKeypointCropRounds;
  int default_fit_steps_ = kDefaultSurfaceFitSteps;
  bool facing_vote_check_ = true;
  bool facing_overlay_check_ = true;
  bool bone_side_check_ = true;
  bool skeleton_twist_ = true;
  const at::Tensor twist_references_;  // TwistReferences(tree_)

  torch::nn::Sequential facing_edges_{nullptr}, facing_encoder_{nullptr}, facing_head_{nullptr};
  torch::nn::Sequential keypoint_edges_{nullptr}, keypoint_encoder_{nullptr},
      keypoint_refine_head_{nullptr}, facing_check_head_{nullptr};
  torch::nn::Sequential keypoint_crop_near_{nullptr}, keypoint_crop_wide_{nullptr},
      keypoint_crop_head_{nullptr};
  std::vector<torch::nn::Sequential> keypoint_context_;  // options_.keypoint_context_layers
  torch::nn::Sequential local_{nullptr}, global_{nullptr}, keypoint_head_{nullptr},
      twist_head_{nullptr}, skin_head_{nullptr}, refine_head_{nullptr};
};
TORCH_MODULE(PoseTransferNet);

/// Puts `net` in eval mode (its readings as a runner makes them) for the guard's lifetime
/// and restores the mode it found, also on early returns.
class EvalModeGuard {
 public:
  explicit EvalModeGuard(PoseTransferNet& net) : net_(net), was_training_(net->is_training()) {
    net_->eval();
  }
  ~EvalModeGuard() {
    if (was_training_) net_->train();
  }
  EvalModeGuard(const EvalModeGuard&) = delete;
  EvalModeGuard& operator=(const EvalModeGuard&) = delete;

 private:
  PoseTransferNet& net_;
  const bool was_training_;
};

/// The mirror partner of each joint of `tree` (its name with "left" and "right" swapped;
/// itself when its name has neither), or empty when some partner is missing.
std::vector<int64_t> MirrorJoints(const KinematicTree& tree);

/// (cos, sin) (B, 2) of the yaw about +Y that turns +Z onto the facing of joints
/// (B, K, 3) of `tree`: humanoids face (left_hip - right_hip) x Y, quadrupeds face
/// pelvis -> spine1, both projected onto the floor.
at::Tensor FacingFromJoints(const KinematicTree& tree, const at::Tensor& joints);

/// Index (B,) of the yaw bin holding each (cos, sin) facing (B, 2).
at::Tensor FacingBin(const at::Tensor& cos_sin);

/// Whether each facing estimate, log-probabilities (B, kFacingBins) of the yaw bins, is
/// ambiguous (kFacingOppositeRatio, kFacingMinConfidence). (B,) bool.
at::Tensor FacingIsAmbiguous(const at::Tensor& log_p);

/// Whether the vote check turns each facing estimate round (B,) bool: from the facing
/// network's log-probabilities (B, kFacingBins), whose best bin the estimate is in, and
/// FacingVoteGain (B,) at the estimate (kFacingVoteWeight, kFacingOppositeRatio).
at::Tensor TurnByVotes(const at::Tensor& facing_log_p, const at::Tensor& gain);

/// The probability (B,) that facing scores (B, kFacingBins) (logits or log-probabilities)
/// give within one bin of the bin holding each (cos, sin) facing (B, 2).
at::Tensor FacingProbabilityNear(const at::Tensor& facing_scores, const at::Tensor& cos_sin);

/// log(P(opposite) / P(best)) (B,) of facing log-probabilities (B, kFacingBins): the
/// probability within one bin of the bin opposite the best against that within one bin
/// of the best.
at::Tensor OppositeFacingLogRatio(const at::Tensor& facing_log_p);

/// Rotations about +Y (B, 3, 3) from (cos, sin) pairs (B, 2), normalised first.
at::Tensor YawRotation(const at::Tensor& cos_sin);

/// Indices (B, N, k) of the k nearest other points of each point of `points` (B, N, 3),
/// nearest first, equally near ones by index (exact: a k-d tree per row, on the CPU; no
/// gradient flows through indices). Requires k < N.
at::Tensor NearestNeighbours(const at::Tensor& points, int64_t k);

/// Indices (B, K, m) of the m = min(count, N) points of `points` (B, N, 3) nearest to each
/// of `centres` (B, K, 3), nearest first (exact, a k-d tree per row on the CPU; no gradient).
at::Tensor NearestToCentres(const at::Tensor& points, const at::Tensor& centres, int64_t count);

/// Up to `count` of points (B, N, D), evenly spaced in input order: (B, min(N, count), D).
at::Tensor EvenlySpaced(const at::Tensor& points, int64_t count);

/// Edge inputs (B, N, k, 6) of points (B, N, 3): each point with 10 x the offset to each of
/// its min(k, N - 1) nearest neighbours. `neighbours`, when given, supplies their indices
/// (B, N, k) if defined, or receives them (NearestNeighbours) if not.
at::Tensor EdgeInputs(const at::Tensor& points, int64_t k, at::Tensor* neighbours = nullptr);

/// Offsets (B, N, k, 3) from each point of `points` (B, N, 3) to its `neighbours`
/// (B, N, k indices, e.g. from NearestNeighbours).
at::Tensor NeighbourOffsets(const at::Tensor& points, const at::Tensor& neighbours);

/// Rows (B, N, k, C) of `values` (B, N, C) at `neighbours` (B, N, k indices).
at::Tensor GatherNeighbours(const at::Tensor& values, const at::Tensor& neighbours);

/// Each row's k nearest other rows of `features` (B, N, C) by Euclidean distance (B, N, k
/// indices; exact, no gradient). Requires k < N.
at::Tensor FeatureNeighbours(const at::Tensor& features, int64_t k);

/// `mlp` (its first module a Linear) applied to the rows of cat(parts, -1), where each
/// part is per point (B, N, C_i) or per mesh (B, C_i, repeated for every point), without
/// repeating the per-mesh parts N times: their columns of the first layer act once per
/// mesh. Equal to mlp->forward of the concatenation up to rounding; (B, N, out).
at::Tensor ForwardWithMeshFeatures(torch::nn::Sequential& mlp,
                                   const std::vector<at::Tensor>& parts);

/// Distances (B, N, K) from points (B, N, 3) to the K bone segments of `tree` given its
/// joints (B, K, 3): bone k runs from joint k to its primary child, or for a leaf along
/// its parent's bone by kLeafBoneExtension of that bone's length.
at::Tensor BoneDistances(const KinematicTree& tree, const at::Tensor& points,
                         const at::Tensor& joints);
/// Offsets (B, N, K, 3) to points (B, N, 3) from their nearest points on those bones.
at::Tensor BoneOffsets(const KinematicTree& tree, const at::Tensor& points,
                       const at::Tensor& joints);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_MODEL_POSE_TRANSFER_NET_H_
