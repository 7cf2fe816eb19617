#include "pipeline/geometry/canonical_frame.h"

#include <random>

#include <Eigen/LU>

#include <gtest/gtest.h>

#include "tests/testing/status_matchers.h"
#include "tests/testing/test_meshes.h"

namespace posetransfer::pipeline {
namespace {

using ::posetransfer::testing::StatusIs;

constexpr UpAxis kAllAxes[] = {UpAxis::kPlusY,  UpAxis::kPlusZ,  UpAxis::kPlusX,
                               UpAxis::kMinusY, UpAxis::kMinusZ, UpAxis::kMinusX};

Vertices RandomBlob(uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  Vertices V(500, 3);
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    V.row(i) << 3.0f + 40.0f * normal(rng), -7.0f + 90.0f * normal(rng), 12.0f * normal(rng);
  }
  return V;
}

TEST(CanonicalFrame, UpAxisRotationsAreProperAndMapUpToY) {
  const Eigen::Vector3d up[] = {{0, 1, 0}, {0, 0, 1}, {1, 0, 0},
                                {0, -1, 0}, {0, 0, -1}, {-1, 0, 0}};
  for (int a = 0; a < 6; ++a) {
    const Eigen::Matrix3d R = UpAxisToYUp(kAllAxes[a]);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    EXPECT_TRUE((R * R.transpose()).isIdentity(1e-12));
    EXPECT_TRUE((R * up[a]).isApprox(Eigen::Vector3d(0, 1, 0)));
  }
  // Z-up files (Blender) face -Y; glTF faces +Z: the conversion takes -Y to +Z.
  EXPECT_TRUE((UpAxisToYUp(UpAxis::kPlusZ) * Eigen::Vector3d(0, -1, 0))
                  .isApprox(Eigen::Vector3d(0, 0, 1)));
}

TEST(CanonicalFrame, RoundTripIsExactForEveryAxis) {
  const Vertices V = RandomBlob(1);
  for (UpAxis up : kAllAxes) {
    PT_ASSERT_OK_AND_ASSIGN(const CanonicalFrame frame, FitCanonicalFrame(V, up));
    const Vertices C = ToCanonical(V, frame);
    // Unit largest side, centred box.
    const Eigen::RowVector3f lo = C.colwise().minCoeff(), hi = C.colwise().maxCoeff();
    EXPECT_NEAR((hi - lo).maxCoeff(), 1.0f, 1e-6f);
    EXPECT_LT((0.5f * (lo + hi)).norm(), 1e-6f);
    const Vertices back = FromCanonical(C, frame);
    EXPECT_LT((back - V).cwiseAbs().maxCoeff(), 1e-4f * V.cwiseAbs().maxCoeff() * 1e-1f);
  }
}

TEST(CanonicalFrame, CanonicalCoordinatesIgnoreTranslationAndScale) {
  const Vertices V = RandomBlob(2);
  Vertices moved = (V * 37.5f).rowwise() + Eigen::RowVector3f(1000.0f, -20.0f, 5.0f);
  PT_ASSERT_OK_AND_ASSIGN(const CanonicalFrame a, FitCanonicalFrame(V, UpAxis::kPlusY));
  PT_ASSERT_OK_AND_ASSIGN(const CanonicalFrame b, FitCanonicalFrame(moved, UpAxis::kPlusY));
  EXPECT_LT((ToCanonical(V, a) - ToCanonical(moved, b)).cwiseAbs().maxCoeff(), 1e-5f);
}

TEST(CanonicalFrame, RefusesEmptyNonFiniteAndFlatInput) {
  EXPECT_THAT(FitCanonicalFrame(Vertices(0, 3), UpAxis::kPlusY),
              StatusIs(absl::StatusCode::kInvalidArgument));
  Vertices nan = RandomBlob(3);
  nan(4, 1) = std::nanf("");
  EXPECT_THAT(FitCanonicalFrame(nan, UpAxis::kPlusY),
              StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(FitCanonicalFrame(Vertices::Ones(10, 3), UpAxis::kPlusY),
              StatusIs(absl::StatusCode::kInvalidArgument));
}

TEST(CanonicalFrame, ParseUpAxis) {
  EXPECT_EQ(*ParseUpAxis("+Z"), UpAxis::kPlusZ);
  EXPECT_EQ(*ParseUpAxis("y"), UpAxis::kPlusY);
  EXPECT_EQ(*ParseUpAxis("-x"), UpAxis::kMinusX);
  EXPECT_THAT(ParseUpAxis("up"), StatusIs(absl::StatusCode::kInvalidArgument));
}

TEST(CanonicalFrame, ForwardYawTurnsPlusZOntoTheForwardAxisOfEveryUpAxis) {
  for (UpAxis up : {UpAxis::kPlusY, UpAxis::kPlusZ, UpAxis::kPlusX, UpAxis::kMinusY, UpAxis::kMinusZ,
                    UpAxis::kMinusX}) {
    for (UpAxis forward : {UpAxis::kPlusY, UpAxis::kPlusZ, UpAxis::kPlusX, UpAxis::kMinusY,
                           UpAxis::kMinusZ, UpAxis::kMinusX}) {
      const Eigen::Vector3d f = UpAxisToYUp(up) * UpAxisToYUp(forward).transpose() * Eigen::Vector3d::UnitY();
      const absl::StatusOr<Eigen::Vector2d> yaw = ForwardYaw({up, forward});
      if (std::abs(f.y()) > 0.5) {  // along up
        EXPECT_THAT(yaw, StatusIs(absl::StatusCode::kInvalidArgument));
        continue;
      }
      ASSERT_TRUE(yaw.ok());
      // The yaw (cos t, sin t) about +Y takes +Z to (sin t, 0, cos t) = the forward axis.
      EXPECT_TRUE(Eigen::Vector3d(yaw->y(), 0, yaw->x()).isApprox(f, 1e-12));
    }
  }
  EXPECT_EQ(*ParseForwardAxis("", UpAxis::kPlusY), std::nullopt);
  EXPECT_EQ(*ParseForwardAxis("-x", UpAxis::kPlusY), UpAxis::kMinusX);
  EXPECT_THAT(ParseForwardAxis("+y", UpAxis::kPlusY), StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(ParseForwardAxis("front", UpAxis::kPlusY), StatusIs(absl::StatusCode::kInvalidArgument));
}

}  // namespace
}  // namespace posetransfer::pipeline
