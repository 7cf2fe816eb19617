// Scoring a transfer method over a test pair list: PMD, CD (x1e-4), keypoint error (mm)
// and skinning-weight error, with failures counted instead of aborting the run.
#ifndef POSETRANSFER_PIPELINE_EVAL_EVALUATE_H_
#define POSETRANSFER_PIPELINE_EVAL_EVALUATE_H_

#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "pipeline/codec/vertex_attribute.h"
#include "pipeline/data/mesh_record.h"
#include "pipeline/eval/pair_list.h"
#include "pipeline/skeleton/kinematic_tree.h"

namespace posetransfer::pipeline {

/// Everything a method may see of one pair, plus what only oracles may use (truth
/// rotations in the labels and `true_weights`).
struct PairInputs {
  const KinematicTree* tree = nullptr;
  AttributedMesh source, target;
  MeshLabels source_labels, target_labels;
  AttributeValues true_weights;  // #V_source by K
};

struct TransferOutput {
  Vertices V;                              // source order and frame
  std::optional<Keypoints> keypoints;      // K by 3 when the method has them
  std::optional<AttributeValues> weights;  // #V by K when the method has them
  /// Where the method took each mesh's front to point (unit, horizontal, the mesh's own
  /// +Y-up frame), when it has a facing.
  std::optional<Eigen::Vector3d> source_forward, target_forward;
};

using TransferMethod = std::function<absl::StatusOr<TransferOutput>(const PairInputs&)>;

/// "source" (no transfer), "oracle" and "oracle-no-twist". NotFound for other names.
/// Methods return FailedPrecondition for pairs they cannot handle (they are skipped).
absl::StatusOr<TransferMethod> BuiltinMethod(const std::string& name);

struct PairScore {
  bool failed = false;
  /// The method declined the pair (FailedPrecondition, e.g. a model of another skeleton);
  /// neither scored nor counted as a failure.
  bool skipped = false;
  std::string error;
  double pmd = 0, cd = 0;  // x1e-4
  std::optional<double> keypoint_mm, weight_error;
  /// Angle (degrees, 0-180) between the method's forward of each mesh and that of its
  /// labelled keypoints (LabelledForward), when the method has one.
  std::optional<double> source_facing_deg, target_facing_deg;
};

struct ListReport {
  std::string list;
  std::vector<PairScore> pairs;
  int failures = 0;
  int skipped = 0;
  int scored = 0;
  double pmd = 0, cd = 0;                    // means over scored pairs, x1e-4
  std::optional<double> keypoint_mm, weight_error;
  /// Per joint (name, mm; the tree's order), the mean over scored pairs of that joint's
  /// KeypointErrorsMm; empty when no pair had keypoints or the list mixes skeletons.
  std::vector<std::pair<std::string, double>> keypoint_mm_by_joint;
  /// Scored pairs where the method read a mesh (source or target) facing more than 90
  /// degrees from its labels: a result posed from behind. Counted only where the method
  /// has facings (then `facing_pairs` > 0).
  int facing_turned = 0, facing_pairs = 0;
};

/// The horizontal unit forward (+Y up) of labelled joints (K by 3) of `tree`, the facing
/// the networks are trained to (FacingFromJoints, in LibTorch): humanoids face
/// (left_hip - right_hip) x Y, other trees along the root's bone (the quadruped's pelvis
/// -> spine1). Zero where that direction is vertical or the root has no bone.
Eigen::Vector3d LabelledForward(const KinematicTree& tree, const Keypoints& joints);

/// Per joint (K), the distance in millimetres between corresponding keypoints (K by 3,
/// metres) after centring each set on its own mean (translation does not count, as for
/// PMD).
Eigen::VectorXd KeypointErrorsMm(const Keypoints& a, const Keypoints& b);

/// Keypoint error in millimetres: the mean of KeypointErrorsMm over the joints.
double KeypointErrorMm(const Keypoints& a, const Keypoints& b);

/// Mean over vertices of half the L1 distance between weight rows (0 = identical,
/// 1 = disjoint supports).
double SkinningWeightError(const AttributeValues& a, const AttributeValues& b);

/// Scores `method` on ROOT/test/LIST.json. `on_pair` (optional) sees each pair's inputs,
/// output and score, e.g. to render previews. Errors only for unreadable lists;
/// per-pair failures are counted in the report.
absl::StatusOr<ListReport> EvaluateList(
    const std::string& root, const std::string& list, const TransferMethod& method,
    const std::function<void(int, const PairInputs&, const TransferOutput&, const Vertices&)>&
        on_pair = nullptr);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_EVAL_EVALUATE_H_
