#include "pipeline/eval/evaluate.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "absl/strings/str_cat.h"
#include "pipeline/codec/mesh_file.h"
#include "pipeline/common/status_macros.h"
#include "pipeline/eval/oracle_transfer.h"
#include "pipeline/geometry/pose_metrics.h"
#include "pipeline/skeleton/standard_trees.h"

namespace posetransfer::pipeline {
namespace {

absl::StatusOr<PairInputs> LoadPair(const std::string& root, const PairEntry& entry) {
  PairInputs in;
  PT_ASSIGN_OR_RETURN(in.tree, StandardTree(entry.tree));
  PT_ASSIGN_OR_RETURN(in.source, ReadMeshFile(entry.source + ".drc"));
  PT_ASSIGN_OR_RETURN(in.target, ReadMeshFile(entry.target + ".drc"));
  PT_ASSIGN_OR_RETURN(in.source_labels, ReadMeshLabels(entry.source));
  PT_ASSIGN_OR_RETURN(in.target_labels, ReadMeshLabels(entry.target));
  PT_ASSIGN_OR_RETURN(const AttributedMesh rest,
                      ReadMeshFile(IdentityRestMeshPath(root, entry.source_identity,
                                                        entry.source_resolution)));
  if (rest.attributes.empty() || rest.mesh.num_vertices() != in.source.mesh.num_vertices()) {
    return absl::DataLossError(absl::StrCat("rest mesh of ", entry.source_identity,
                                            " lacks skinning weights or does not match"));
  }
  in.true_weights = rest.attributes[0].values;
  return in;
}

TransferMethod Oracle(bool use_twist) {
  return [use_twist](const PairInputs& in) -> absl::StatusOr<TransferOutput> {
    if (in.source_labels.local_rotations.empty() || in.target_labels.local_rotations.empty()) {
      return absl::FailedPreconditionError("the oracle needs the true joint rotations");
    }
    const OracleResult r = OracleTransfer(*in.tree, in.source.mesh.V, in.true_weights,
                                          in.source_labels, in.target_labels, use_twist);
    return TransferOutput{r.V, r.keypoints, in.true_weights};
  };
}

}  // namespace

absl::StatusOr<TransferMethod> BuiltinMethod(const std::string& name) {
  if (name == "source") {
    return TransferMethod([](const PairInputs& in) -> absl::StatusOr<TransferOutput> {
      return TransferOutput{in.source.mesh.V, in.source_labels.keypoints, std::nullopt};
    });
  }
  if (name == "oracle") return Oracle(true);
  if (name == "oracle-no-twist") return Oracle(false);
  return absl::NotFoundError(absl::StrCat("unknown method '", name,
                                          "'; built in: source, oracle, oracle-no-twist"));
}

Eigen::Vector3d LabelledForward(const KinematicTree& tree, const Keypoints& joints) {
  Eigen::Vector3d forward = Eigen::Vector3d::Zero();
  const absl::StatusOr<int> left = tree.JointIndex("left_hip"), right = tree.JointIndex("right_hip");
  if (left.ok() && right.ok()) {
    const Eigen::Vector3d across = (joints.row(*left) - joints.row(*right)).cast<double>();
    forward = across.cross(Eigen::Vector3d::UnitY());
  } else if (tree.primary_child()[0] != KinematicTree::kNone) {
    forward = (joints.row(tree.primary_child()[0]) - joints.row(0)).cast<double>();
  }
  forward.y() = 0;
  return forward.norm() > 1e-9 ? Eigen::Vector3d(forward.normalized()) : Eigen::Vector3d::Zero();
}

Eigen::VectorXd KeypointErrorsMm(const Keypoints& a, const Keypoints& b) {
  const Keypoints ca = a.rowwise() - a.colwise().mean();
  const Keypoints cb = b.rowwise() - b.colwise().mean();
  return 1000.0 * (ca - cb).rowwise().norm();
}

double KeypointErrorMm(const Keypoints& a, const Keypoints& b) {
  return KeypointErrorsMm(a, b).mean();
}

double SkinningWeightError(const AttributeValues& a, const AttributeValues& b) {
  return 0.5 * (a - b).cwiseAbs().rowwise().sum().cast<double>().mean();
}

absl::StatusOr<ListReport> EvaluateList(
    const std::string& root, const std::string& list, const TransferMethod& method,
    const std::function<void(int, const PairInputs&, const TransferOutput&, const Vertices&)>&
        on_pair) {
  PT_ASSIGN_OR_RETURN(const std::vector<PairEntry> entries, ReadPairList(root, list));
  ListReport report;
  report.list = list;
  double kp_sum = 0, w_sum = 0;
  // Per joint of `joint_tree`, sums over the pairs; a list that mixes trees has none.
  Eigen::VectorXd kp_by_joint;
  const KinematicTree* joint_tree = nullptr;
  bool mixed_trees = false;
  int kp_count = 0, w_count = 0, scored = 0;
  for (size_t i = 0; i < entries.size(); ++i) {
    PairScore score;
    auto fail = [&](const absl::Status& s) {
      score.failed = true;
      score.error = s.ToString();
      ++report.failures;
    };
    absl::StatusOr<PairInputs> in = LoadPair(root, entries[i]);
    absl::StatusOr<AttributedMesh> truth = ReadMeshFile(entries[i].truth + ".drc");
    absl::StatusOr<MeshLabels> truth_labels = ReadMeshLabels(entries[i].truth);
    if (!in.ok() || !truth.ok() || !truth_labels.ok()) {
      fail(!in.ok() ? in.status() : !truth.ok() ? truth.status() : truth_labels.status());
      report.pairs.push_back(score);
      continue;
    }
    absl::StatusOr<TransferOutput> out = method(*in);
    const int64_t k = in->tree->num_joints();
    if (out.ok() && ((out->keypoints && out->keypoints->rows() != k) ||
                     (out->weights && out->weights->cols() != k))) {
      out = absl::FailedPreconditionError("the method answered for another skeleton");
    }
    if (!out.ok() && absl::IsFailedPrecondition(out.status())) {
      score.skipped = true;
      ++report.skipped;
    } else if (!out.ok()) {
      fail(out.status());
    } else {
      absl::StatusOr<double> pmd = PointwiseMeshDistance(out->V, truth->mesh.V);
      absl::StatusOr<double> cd = ChamferDistance(out->V, truth->mesh.V);
      if (!pmd.ok() || !cd.ok() || !out->V.allFinite()) {
        fail(!pmd.ok() ? pmd.status() : !cd.ok() ? cd.status()
                                                 : absl::InternalError("non-finite output"));
      } else {
        score.pmd = *pmd * kMetricReportScale;
        score.cd = *cd * kMetricReportScale;
        report.pmd += score.pmd;
        report.cd += score.cd;
        ++scored;
        if (out->keypoints) {
          const Eigen::VectorXd errors = KeypointErrorsMm(*out->keypoints, truth_labels->keypoints);
          score.keypoint_mm = errors.mean();
          if (joint_tree == nullptr) {
            joint_tree = in->tree;
            kp_by_joint = Eigen::VectorXd::Zero(errors.size());
          }
          if (in->tree == joint_tree) {
            kp_by_joint += errors;
          } else {
            mixed_trees = true;
          }
          kp_sum += *score.keypoint_mm;
          ++kp_count;
        }
        // Angle of a method's forward from the labels' (none where either is unknown).
        auto facing_deg = [&](const std::optional<Eigen::Vector3d>& forward,
                              const Keypoints& labels) -> std::optional<double> {
          const Eigen::Vector3d truth = LabelledForward(*in->tree, labels);
          if (!forward || truth.isZero()) return std::nullopt;
          return std::acos(std::clamp(forward->normalized().dot(truth), -1.0, 1.0)) * 180 / M_PI;
        };
        score.source_facing_deg = facing_deg(out->source_forward, in->source_labels.keypoints);
        score.target_facing_deg = facing_deg(out->target_forward, in->target_labels.keypoints);
        if (score.source_facing_deg || score.target_facing_deg) {
          ++report.facing_pairs;
          report.facing_turned += score.source_facing_deg.value_or(0) > 90 ||
                                  score.target_facing_deg.value_or(0) > 90;
        }
        if (out->weights) {
          score.weight_error = SkinningWeightError(*out->weights, in->true_weights);
          w_sum += *score.weight_error;
          ++w_count;
        }
        if (on_pair) on_pair(static_cast<int>(i), *in, *out, truth->mesh.V);
      }
    }
    report.pairs.push_back(score);
  }
  report.scored = scored;
  if (scored > 0) {
    report.pmd /= scored;
    report.cd /= scored;
  }
  if (kp_count > 0) {
    report.keypoint_mm = kp_sum / kp_count;
    for (int64_t j = 0; j < kp_by_joint.size() && !mixed_trees; ++j) {
      report.keypoint_mm_by_joint.emplace_back(joint_tree->joint_names()[j],
                                               kp_by_joint[j] / kp_count);
    }
  }
  if (w_count > 0) report.weight_error = w_sum / w_count;
  return report;
}

}  // namespace posetransfer::pipeline
