#include "pipeline/eval/oracle_transfer.h"

#include <random>

#include <gtest/gtest.h>

#include "pipeline/geometry/pose_metrics.h"
#include "pipeline/skeleton/standard_trees.h"
#include "pipeline/synth/character.h"
#include "pipeline/synth/pose_mesh.h"
#include "pipeline/synth/poses.h"

namespace posetransfer::pipeline {
namespace {

using synth::Character;
using synth::Pose;

MeshLabels LabelsOf(const synth::PosedMesh& posed, const Pose& pose) {
  MeshLabels l;
  l.keypoints = posed.joints;
  l.local_rotations = pose.local;
  return l;
}

struct Case {
  double oracle_pmd, no_twist_pmd, source_pmd;
};

// Transfers pose `target_pose` of identity b onto identity a posed in `source_pose`.
Case Transfer(const KinematicTree& tree, const Character& a, const Character& b,
              const Pose& source_pose, const Pose& target_pose) {
  const auto& ra = a.train;
  const synth::PosedMesh source =
      synth::PoseRestMesh(tree, a.rest_joints, ra.mesh.V, ra.weights, source_pose);
  const synth::PosedMesh target =
      synth::PoseRestMesh(tree, b.rest_joints, b.train.mesh.V, b.train.weights, target_pose);
  const synth::PosedMesh truth =
      synth::PoseRestMesh(tree, a.rest_joints, ra.mesh.V, ra.weights, target_pose);
  const MeshLabels s = LabelsOf(source, source_pose), t = LabelsOf(target, target_pose);
  const OracleResult with = OracleTransfer(tree, source.V, ra.weights, s, t, true);
  const OracleResult without = OracleTransfer(tree, source.V, ra.weights, s, t, false);
  return {*PointwiseMeshDistance(with.V, truth.V) * kMetricReportScale,
          *PointwiseMeshDistance(without.V, truth.V) * kMetricReportScale,
          *PointwiseMeshDistance(source.V, truth.V) * kMetricReportScale};
}

TEST(OracleTransfer, ReproducesTheTruthForRestPoseSources) {
  for (const KinematicTree* tree : {&Humanoid24Tree(), &Quadruped26Tree()}) {
    const Character a = synth::BuildCharacter(*tree, "a", 11);
    const Character b = synth::BuildCharacter(*tree, "b", 12);
    std::mt19937_64 rng(13);
    for (int i = 0; i < 5; ++i) {
      const Pose target = i % 2 ? synth::SamplePose(*tree, rng)
                                : synth::ClipPose(*tree, synth::ClipNames(*tree)[i], 7, 30,
                                                  0.5, 1.0, 40.0 * i);
      const Case c = Transfer(*tree, a, b, synth::RestPose(*tree), target);
      EXPECT_LT(c.oracle_pmd, 1e-6) << tree->name() << " pose " << i;
      EXPECT_GE(c.no_twist_pmd, c.oracle_pmd - 1e-9);  // twist never hurts
      EXPECT_GT(c.source_pmd, 1.0);                      // the pose really changed
    }
  }
}

// Posed sources: skinning a posed mesh with rest-pose weights cannot be exact; this error
// is the floor of every LBS-based method and far below no transfer at all.
TEST(OracleTransfer, PosedSourcesHaveASmallLbsFloor) {
  const KinematicTree& tree = Humanoid24Tree();
  const Character a = synth::BuildCharacter(tree, "a", 21);
  const Character b = synth::BuildCharacter(tree, "b", 22);
  std::mt19937_64 rng(23);
  double oracle = 0, source = 0;
  for (int i = 0; i < 6; ++i) {
    const Case c = Transfer(tree, a, b, synth::SamplePose(tree, rng), synth::SamplePose(tree, rng));
    oracle += c.oracle_pmd / 6;
    source += c.source_pmd / 6;
  }
  std::printf("posed-source oracle floor: PMD %.4f (no transfer %.1f), x1e-4\n", oracle, source);
  EXPECT_GT(oracle, 1e-6);
  EXPECT_LT(oracle, source / 100);
}

}  // namespace
}  // namespace posetransfer::pipeline
