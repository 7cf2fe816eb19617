#include "pipeline/synth/poses.h"

#include <Eigen/LU>
#include <gtest/gtest.h>

#include "pipeline/skeleton/standard_trees.h"

namespace posetransfer::pipeline::synth {
namespace {

TEST(Poses, SampledPosesRespectJointLimits) {
  const KinematicTree& tree = Humanoid24Tree();
  std::mt19937_64 rng(5);
  const Joints d = RestDirections(tree);
  for (int i = 0; i < 300; ++i) {
    const Pose p = SamplePose(tree, rng);
    for (int knee : {4, 5}) {  // the shin only swings backwards (-Z)
      EXPECT_LE((p.local[knee] * Eigen::Vector3d(0, -1, 0)).z(), 0.1);
    }
    for (int elbow : {18, 19}) {  // the forearm only folds forwards (+Z)
      const Eigen::Vector3d arm = d.row(elbow == 18 ? 20 : 21).transpose();
      EXPECT_GE((p.local[elbow] * arm).z(), -0.1);
    }
    for (int j = 0; j < tree.num_joints(); ++j) {
      EXPECT_NEAR(p.local[j].determinant(), 1.0, 1e-9);
      if (tree.is_leaf(j)) {  // leaves twist about their parent's bone only
        EXPECT_LT((p.local[j] * d.row(j).transpose() - d.row(j).transpose()).norm(), 1e-9);
      }
    }
  }
}

TEST(Poses, EveryClipMovesAndHasDistinctFrames) {
  for (const KinematicTree* tree : {&Humanoid24Tree(), &Quadruped26Tree()}) {
    const std::vector<std::string> clips = ClipNames(*tree);
    EXPECT_GE(clips.size(), 6u);
    for (const std::string& clip : clips) {
      const Pose a = ClipPose(*tree, clip, 3, 30, 0.0, 1.0, 0.0);
      const Pose b = ClipPose(*tree, clip, 11, 30, 0.0, 1.0, 0.0);
      double moved = 0, changed = 0;
      for (int j = 0; j < tree->num_joints(); ++j) {
        moved += (a.local[j] - Eigen::Matrix3d::Identity()).norm();
        changed += (a.local[j] - b.local[j]).norm();
      }
      EXPECT_GT(moved, 0.3) << clip;
      EXPECT_GT(changed, 0.05) << clip;
    }
  }
}

}  // namespace
}  // namespace posetransfer::pipeline::synth
