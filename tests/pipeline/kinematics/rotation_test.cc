#include "pipeline/kinematics/rotation.h"

#include <cmath>

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include "tests/testing/random_poses.h"

namespace posetransfer::pipeline {
namespace {

using ::posetransfer::testing::MaxAngleBetween;
using ::posetransfer::testing::MaxAbs;
using ::posetransfer::testing::RandomRotations;

void ExpectProperRotations(const at::Tensor& R, double tolerance) {
  const at::Tensor eye = at::eye(3, R.options());
  EXPECT_LT(MaxAbs(at::matmul(R, R.transpose(-1, -2)) - eye), tolerance);
  EXPECT_LT(MaxAbs(at::linalg_det(R) - 1.0), tolerance);
}

TEST(Rotation, SwingTakesFromOntoToForRandomPairs) {
  at::Generator gen = at::detail::createCPUGenerator(1);
  const at::Tensor a = at::randn({1000, 3}, gen, at::kDouble);
  const at::Tensor b = at::randn({1000, 3}, gen, at::kDouble) * 3.0;
  const at::Tensor R = SwingRotation(a, b);
  ExpectProperRotations(R, 1e-12);
  const at::Tensor moved = at::matmul(R, SafeNormalize(a).unsqueeze(-1)).squeeze(-1);
  EXPECT_LT(MaxAbs(moved - SafeNormalize(b)), 1e-12);
  // Minimal: it turns by exactly the angle between the two vectors.
  const at::Tensor between =
      at::atan2(SafeNorm(at::cross(a, b, -1)), (a * b).sum(-1));
  EXPECT_LT(MaxAbs(RotationAngle(R) - between), 1e-12);
}

TEST(Rotation, SwingOfParallelAntiParallelAndZeroVectors) {
  const at::Tensor a = at::tensor({1.0, 2.0, -0.5, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0},
                                  at::kDouble)
                           .view({4, 3});
  const at::Tensor eye = at::eye(3, a.options());
  EXPECT_LT(MaxAbs(SwingRotation(a.narrow(0, 0, 3), a.narrow(0, 0, 3) * 2.5) - eye), 1e-15);
  const at::Tensor opposite = SwingRotation(a.narrow(0, 0, 3), -a.narrow(0, 0, 3));
  ExpectProperRotations(opposite, 1e-12);
  const at::Tensor flipped =
      at::matmul(opposite, SafeNormalize(a.narrow(0, 0, 3)).unsqueeze(-1)).squeeze(-1);
  EXPECT_LT(MaxAbs(flipped + SafeNormalize(a.narrow(0, 0, 3))), 1e-12);
  EXPECT_LT(MaxAbs(SwingRotation(a.narrow(0, 3, 1), a.narrow(0, 0, 1)) - eye), 1e-15);
  // Nearly opposite: both formulas agree across the switch.
  for (double eps : {1e-3, 3e-2, 0.2}) {
    const at::Tensor from = at::tensor({0.0, 1.0, 0.0}, at::kDouble);
    const at::Tensor to = at::tensor({eps, -1.0, 0.0}, at::kDouble);
    const at::Tensor moved = at::matmul(SwingRotation(from, to), from);
    EXPECT_LT(MaxAbs(moved - SafeNormalize(to)), 1e-12) << eps;
  }
}

TEST(Rotation, SwingGradientIsFiniteAtAntiParallel) {
  const at::Tensor from = at::tensor({0.0, 1.0, 0.0}, at::kDouble).requires_grad_(true);
  const at::Tensor to = at::tensor({0.0, -2.0, 0.0}, at::kDouble).requires_grad_(true);
  SwingRotation(from, to).sum().backward();
  EXPECT_TRUE(at::isfinite(from.grad()).all().item<bool>());
  EXPECT_TRUE(at::isfinite(to.grad()).all().item<bool>());
}

TEST(Rotation, TwistAngleInvertsTwistRotationAndSwingTwistRecomposes) {
  at::Generator gen = at::detail::createCPUGenerator(2);
  const at::Tensor axis = at::randn({500, 3}, gen, at::kDouble);
  const at::Tensor phi = at::rand({500}, gen, at::kDouble) * 6.2 - 3.1;
  const at::Tensor twist = TwistRotation(axis, at::stack({phi.cos(), phi.sin()}, -1) * 4.0);
  ExpectProperRotations(twist, 1e-12);
  EXPECT_LT(MaxAbs(TwistAngle(twist, axis) - phi), 1e-10);
  // Any rotation = Swing(u -> R u) Twist(u, TwistAngle(R, u)).
  const at::Tensor R = RandomRotations({500}, at::kDouble, gen);
  const at::Tensor angle = TwistAngle(R, axis);
  const at::Tensor u = SafeNormalize(axis);
  const at::Tensor rebuilt =
      at::matmul(SwingRotation(u, at::matmul(R, u.unsqueeze(-1)).squeeze(-1)),
                 TwistRotation(u, at::stack({angle.cos(), angle.sin()}, -1)));
  EXPECT_LT(MaxAbs(rebuilt - R), 1e-10);
}

TEST(Rotation, RelativeTwistIsTheDifferenceNotTheSum) {
  at::Generator gen = at::detail::createCPUGenerator(3);
  const at::Tensor s = at::rand({100}, gen, at::kDouble) * 6 - 3;
  const at::Tensor t = at::rand({100}, gen, at::kDouble) * 6 - 3;
  const at::Tensor rel =
      RelativeTwist(at::stack({s.cos(), s.sin()}, -1) * 2.0, at::stack({t.cos(), t.sin()}, -1));
  EXPECT_LT(MaxAbs(rel.select(-1, 0) - (t - s).cos()), 1e-12);
  EXPECT_LT(MaxAbs(rel.select(-1, 1) - (t - s).sin()), 1e-12);
}

TEST(Rotation, RotationAngleIsAccurateNearZeroAndPi) {
  for (double angle : {1e-7, 1e-3, 1.0, 3.0, M_PI - 1e-6}) {
    const at::Tensor axis = at::tensor({0.36, 0.48, 0.8}, at::kDouble);
    const at::Tensor R = AxisAngleRotation(axis, at::tensor(std::cos(angle), at::kDouble),
                                           at::tensor(std::sin(angle), at::kDouble));
    EXPECT_NEAR(RotationAngle(R).item<double>(), angle, 1e-12 + 1e-9 * angle);
  }
}

TEST(Rotation, KabschRecoversRotationsAndIgnoresTargetScale) {
  at::Generator gen = at::detail::createCPUGenerator(4);
  const at::Tensor R = RandomRotations({50}, at::kDouble, gen);
  const at::Tensor a = at::randn({50, 6, 3}, gen, at::kDouble);
  const at::Tensor b = at::matmul(a, R.transpose(-1, -2));
  EXPECT_LT(MaxAngleBetween(KabschRotation(a, b), R), 1e-10);
  EXPECT_LT(MaxAngleBetween(KabschRotation(a, b * 1234.5), R), 1e-10);
  // A mirrored target still yields a proper rotation.
  const at::Tensor mirrored = b * at::tensor({-1.0, 1.0, 1.0}, at::kDouble);
  ExpectProperRotations(KabschRotation(a, mirrored), 1e-10);
}

}  // namespace
}  // namespace posetransfer::pipeline
