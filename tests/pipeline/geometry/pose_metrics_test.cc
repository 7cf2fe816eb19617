#include "pipeline/geometry/pose_metrics.h"

#include <cstdio>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "pipeline/codec/mesh_file.h"
#include "tests/testing/status_matchers.h"
#include "tests/testing/test_meshes.h"

namespace posetransfer::pipeline {
namespace {

using ::posetransfer::testing::StatusIs;

Vertices RandomPoints(int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  Vertices V(n, 3);
  for (int i = 0; i < n; ++i) V.row(i) << u(rng), u(rng), u(rng);
  return V;
}

TEST(PointwiseMeshDistance, ZeroForTranslatedCopies) {
  const Vertices V = RandomPoints(300, 1);
  const Vertices moved = V.rowwise() + Eigen::RowVector3f(5.0f, -3.0f, 0.5f);
  EXPECT_NEAR(*PointwiseMeshDistance(V, moved), 0.0, 1e-12);
}

TEST(PointwiseMeshDistance, IsMeanSquaredCoordinateDifference) {
  // Both boxes are centred at the origin, so PMD = (1^2 + 0 + 0 + 0 + 2^2 + 0) / 6.
  Vertices A(2, 3), B(2, 3);
  A << -1, -1, -1, 1, 1, 1;
  B << -2, -1, -3, 2, 1, 3;
  EXPECT_NEAR(*PointwiseMeshDistance(A, B), (1.0 + 1.0 + 4.0 + 4.0) / 6.0, 1e-12);
}

TEST(PointwiseMeshDistance, RefusesMismatchedCounts) {
  EXPECT_THAT(PointwiseMeshDistance(RandomPoints(3, 1), RandomPoints(4, 1)),
              StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(PointwiseMeshDistance(Vertices(0, 3), Vertices(0, 3)),
              StatusIs(absl::StatusCode::kInvalidArgument));
}

TEST(ChamferDistance, ZeroForPermutedCopiesAndSymmetric) {
  const Mesh mesh = testing::Icosphere(3);
  EXPECT_NEAR(*ChamferDistance(mesh.V, testing::Shuffled(mesh, 3).V), 0.0, 1e-12);
  const Vertices A = RandomPoints(200, 4), B = RandomPoints(350, 5);
  EXPECT_NEAR(*ChamferDistance(A, B), *ChamferDistance(B, A), 1e-12);
}

TEST(ChamferDistance, MatchesHandComputedValue) {
  // Box-centred, A = {-1, 1} and B = {-0.5, 0.5} on the x axis (B is given shifted by 10):
  // every nearest squared distance is 0.25, so CD = 0.25 + 0.25.
  Vertices A(2, 3), B(2, 3);
  A << -1, 0, 0, 1, 0, 0;
  B << 9.5, 0, 0, 10.5, 0, 0;
  EXPECT_NEAR(*ChamferDistance(A, B), 0.5, 1e-12);
  // Asymmetric sets: A = {-1, 1}, C = {0}: A->C 1, C->A 1.
  Vertices C(1, 3);
  C << 4, 4, 4;
  EXPECT_NEAR(*ChamferDistance(A, C), 2.0, 1e-12);
  EXPECT_THAT(ChamferDistance(A, Vertices(0, 3)),
              StatusIs(absl::StatusCode::kInvalidArgument));
}

// The real development set's README quotes the no-transfer baseline (output = source):
// PMD 629.91 and CD 762.53 (x1e-4) averaged over its 30 triplets.
TEST(PoseMetrics, ReproduceRealDevNoTransferBaseline) {
  double pmd = 0.0, cd = 0.0;
  constexpr int kTriplets = 30;
  for (int i = 0; i < kTriplets; ++i) {
    char id[8];
    std::snprintf(id, sizeof(id), "%02d", i);
    PT_ASSERT_OK_AND_ASSIGN(const AttributedMesh source,
                            ReadMeshFile(testing::RealDevPath(std::string(id) + "_src.obj")));
    PT_ASSERT_OK_AND_ASSIGN(const AttributedMesh truth,
                            ReadMeshFile(testing::RealDevPath(std::string(id) + "_gt.obj")));
    pmd += *PointwiseMeshDistance(source.mesh.V, truth.mesh.V);
    cd += *ChamferDistance(source.mesh.V, truth.mesh.V);
  }
  EXPECT_NEAR(pmd / kTriplets * kMetricReportScale, 629.91, 0.01);
  EXPECT_NEAR(cd / kTriplets * kMetricReportScale, 762.53, 0.01);
}

}  // namespace
}  // namespace posetransfer::pipeline
