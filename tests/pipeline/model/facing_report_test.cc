// The facing an analysis reports (FacingReport): which way the character faces in the
// mesh's own frame, where that came from, and how sure the facing network was.
#include <cmath>
#include <memory>
#include <vector>

#include <ATen/ATen.h>
#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "pipeline/inference/pose_transfer_runner.h"
#include "pipeline/model/pose_transfer_net.h"
#include "pipeline/skeleton/standard_trees.h"
#include "tests/testing/unseen_characters.h"

namespace posetransfer::pipeline {
namespace {

// (cos, sin) (1, 2) of the centre of yaw bin b.
at::Tensor BinCentre(int64_t b) {
  const double yaw = -M_PI + (b + 0.5) * 2 * M_PI / kFacingBins;
  return at::tensor({static_cast<float>(std::cos(yaw)), static_cast<float>(std::sin(yaw))})
      .view({1, 2});
}

TEST(FacingReport, ProbabilityNearAFacingSumsItsBinAndItsNeighbours) {
  // Uniform scores: 3 of the 16 bins, wherever the facing points.
  const at::Tensor uniform = at::zeros({1, kFacingBins});
  for (int64_t b : {0, 5, kFacingBins - 1}) {
    EXPECT_NEAR(FacingProbabilityNear(uniform, BinCentre(b)).item<double>(), 3.0 / kFacingBins,
                1e-6);
  }
  // All the mass in bin 3: near it 1, opposite it 0, two bins away 0; the window wraps
  // round at bin 0.
  at::Tensor peaked = at::full({1, kFacingBins}, -30.0f);
  peaked[0][3] = 0.0f;
  EXPECT_NEAR(FacingProbabilityNear(peaked, BinCentre(3)).item<double>(), 1.0, 1e-6);
  EXPECT_NEAR(FacingProbabilityNear(peaked, BinCentre(4)).item<double>(), 1.0, 1e-6);
  EXPECT_NEAR(FacingProbabilityNear(peaked, BinCentre(5)).item<double>(), 0.0, 1e-6);
  EXPECT_NEAR(FacingProbabilityNear(peaked, -BinCentre(3)).item<double>(), 0.0, 1e-6);
  at::Tensor at_zero = at::full({1, kFacingBins}, -30.0f);
  at_zero[0][kFacingBins - 1] = 0.0f;
  EXPECT_NEAR(FacingProbabilityNear(at_zero, BinCentre(0)).item<double>(), 1.0, 1e-6);
}

// The shipped humanoid model (one thread) and an unseen generated character (+Y up,
// facing the rig's hips say).
struct Shipped {
  std::unique_ptr<PoseTransferRunner> runner;
  testing::UnseenMesh mesh;
};
Shipped LoadShipped() {
  absl::StatusOr<std::unique_ptr<PoseTransferRunner>> runner =
      PoseTransferRunner::Load(POSETRANSFER_SOURCE_DIR "/models/humanoid/17", {.threads = 1});
  EXPECT_TRUE(runner.ok()) << runner.status();
  std::vector<testing::UnseenMesh> meshes =
      testing::UnseenPosedMeshes(Humanoid24Tree(), 1, 1, /*first_seed=*/961, /*pose_seed=*/5);
  return {std::move(*runner), std::move(meshes[0])};
}

// The rig's facing: (left hip - right hip) x Y on the floor, as FacingFromJoints.
Eigen::Vector3d RigForward(const KinematicTree& tree, const synth::Joints& joints) {
  const Eigen::Vector3d side = (joints.row(*tree.JointIndex("left_hip")) -
                                joints.row(*tree.JointIndex("right_hip")))
                                   .transpose();
  return Eigen::Vector3d(side.cross(Eigen::Vector3d::UnitY()).x(), 0.0,
                         side.cross(Eigen::Vector3d::UnitY()).z())
      .normalized();
}

TEST(FacingReport, AGivenForwardAxisIsReportedInTheMeshsFrame) {
  Shipped s = LoadShipped();
  // The same character stored Z-up (Y-up x, y, z -> x, -z, y) and said to face -Y there:
  // the report is that axis, in the stored frame.
  Mesh z_up = s.mesh.mesh;
  for (int i = 0; i < z_up.V.rows(); ++i) {
    const float y = z_up.V(i, 1), z = z_up.V(i, 2);
    z_up.V(i, 1) = -z;
    z_up.V(i, 2) = y;
  }
  absl::StatusOr<AnalysisResult> a =
      s.runner->Analyze(z_up, {UpAxis::kPlusZ, UpAxis::kMinusY}, AnalysisRole::kTarget);
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_EQ(a->facing.origin, FacingReport::Origin::kGiven);
  EXPECT_NEAR((a->facing.forward - Eigen::Vector3d(0, -1, 0)).norm(), 0.0, 1e-6);
  EXPECT_EQ(a->facing.probability, 1.0);
  EXPECT_EQ(a->facing.opposite, 0.0);
  // Given keypoints (a rig) say the facing themselves.
  absl::StatusOr<AnalysisResult> rigged = s.runner->Analyze(
      s.mesh.mesh, {UpAxis::kPlusY, std::nullopt}, AnalysisRole::kTarget, &s.mesh.joints);
  ASSERT_TRUE(rigged.ok()) << rigged.status();
  EXPECT_EQ(rigged->facing.origin, FacingReport::Origin::kFromKeypoints);
  EXPECT_LT((rigged->facing.forward - RigForward(Humanoid24Tree(), s.mesh.joints)).norm(), 1e-5);
}

TEST(FacingReport, AnEstimateIsAUnitVectorOnTheFloorThatTurnsWithTheMesh) {
  Shipped s = LoadShipped();
  const Eigen::Vector3d rig = RigForward(Humanoid24Tree(), s.mesh.joints);
  const Eigen::Matrix3f turn =
      Eigen::AngleAxisf(static_cast<float>(M_PI / 2), Eigen::Vector3f::UnitY()).toRotationMatrix();
  for (int quarter_turns : {0, 1}) {
    Mesh mesh = s.mesh.mesh;
    if (quarter_turns == 1) mesh.V = (mesh.V * turn.transpose()).eval();
    const Eigen::Vector3d expected =
        quarter_turns == 0 ? rig : (turn.cast<double>() * rig).eval();
    absl::StatusOr<AnalysisResult> a = s.runner->Analyze(mesh, {}, AnalysisRole::kTarget);
    ASSERT_TRUE(a.ok()) << a.status();
    const FacingReport& f = a->facing;
    EXPECT_EQ(f.origin, FacingReport::Origin::kEstimated);
    EXPECT_NEAR(f.forward.norm(), 1.0, 1e-9);
    EXPECT_NEAR(f.forward.y(), 0.0, 1e-9);
    // Within two bins (45 degrees) of the rig's facing, and surer of it than of its opposite.
    EXPECT_GT(f.forward.dot(expected), std::cos(M_PI / 4)) << "quarter turns " << quarter_turns;
    EXPECT_GT(f.probability, f.opposite);
    EXPECT_GE(f.opposite, 0.0);
    EXPECT_LE(f.probability + f.opposite, 1.0 + 1e-6);
  }
}

}  // namespace
}  // namespace posetransfer::pipeline
