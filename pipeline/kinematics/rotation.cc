#include "pipeline/kinematics/rotation.h"

#include <ATen/ATen.h>

namespace posetransfer::pipeline {
namespace {

// Identity matrices broadcastable against (..., 3, 3) in the dtype of `like`.
at::Tensor Eye3(const at::Tensor& like) { return at::eye(3, like.options()); }

// Squared lengths below this are treated as zero vectors.
constexpr double kTinySquared = 1e-30;

// Swing's closed form I + [v]x + [v]x^2 / (1 + c) loses accuracy as c -> -1; below this
// cosine the axis-angle form is used instead.
constexpr double kNearlyOppositeCos = -0.99;

// A unit vector perpendicular to the unit vector u (..., 3), smooth away from the switch.
at::Tensor Perpendicular(const at::Tensor& u) {
  at::Tensor x = at::zeros_like(u);
  x.select(-1, 0).fill_(1.0);
  at::Tensor y = at::zeros_like(u);
  y.select(-1, 1).fill_(1.0);
  const at::Tensor use_x = (u.select(-1, 0).abs() < 0.6).unsqueeze(-1);
  return SafeNormalize(at::cross(u, at::where(use_x, x, y), -1));
}

// The vector w with [w]x = (M - M^T) / 2, for M (..., 3, 3). (..., 3).
at::Tensor SkewVector(const at::Tensor& M) {
  const at::Tensor skew = 0.5 * (M - M.transpose(-1, -2));
  return at::stack({skew.select(-1, 1).select(-1, 2), skew.select(-1, 2).select(-1, 0),
                    skew.select(-1, 0).select(-1, 1)},
                   -1);
}

// cos of the rotation angle of R (..., 3, 3), from trace = 1 + 2 cos.
at::Tensor CosAngle(const at::Tensor& R) {
  return 0.5 * (R.diagonal(0, -2, -1).sum(-1) - 1);
}

}  // namespace

at::Tensor SkewMatrix(const at::Tensor& v) {
  TORCH_CHECK(v.size(-1) == 3, "SkewMatrix expects (..., 3), got ", v.sizes());
  const at::Tensor x = v.select(-1, 0);
  const at::Tensor y = v.select(-1, 1);
  const at::Tensor z = v.select(-1, 2);
  const at::Tensor o = at::zeros_like(x);
  return at::stack({o, -z, y, z, o, -x, -y, x, o}, -1).unflatten(-1, {3, 3});
}

at::Tensor SafeNorm(const at::Tensor& x) {
  const at::Tensor sq = x.square().sum(-1);
  const at::Tensor nonzero = sq > kTinySquared;
  // sqrt of a clamped value keeps the gradient finite; zero vectors get length 0.
  return at::where(nonzero, at::where(nonzero, sq, at::ones_like(sq)).sqrt(),
                   at::zeros_like(sq));
}

at::Tensor SafeNormalize(const at::Tensor& x) {
  const at::Tensor n = SafeNorm(x).unsqueeze(-1);
  return x / at::where(n > 0, n, at::ones_like(n));
}

at::Tensor AxisAngleRotation(const at::Tensor& axis, const at::Tensor& cos_angle,
                             const at::Tensor& sin_angle) {
  TORCH_CHECK(axis.size(-1) == 3, "AxisAngleRotation expects axes (..., 3), got ",
              axis.sizes());
  const at::Tensor c = cos_angle.unsqueeze(-1).unsqueeze(-1);
  const at::Tensor s = sin_angle.unsqueeze(-1).unsqueeze(-1);
  const at::Tensor outer = axis.unsqueeze(-1) * axis.unsqueeze(-2);
  return c * Eye3(axis) + s * SkewMatrix(axis) + (1 - c) * outer;
}

at::Tensor SwingRotation(const at::Tensor& from, const at::Tensor& to) {
  TORCH_CHECK(from.size(-1) == 3 && to.size(-1) == 3,
              "SwingRotation expects (..., 3) vectors, got ", from.sizes(), " and ",
              to.sizes());
  const at::Tensor a = SafeNormalize(from);
  const at::Tensor b = SafeNormalize(to);
  const at::Tensor c = (a * b).sum(-1);
  const at::Tensor v = at::cross(a, b, -1);
  const at::Tensor sin_angle = SafeNorm(v);
  const at::Tensor opposite = c < kNearlyOppositeCos;

  // Closed form, exact and smooth for c > -1 (includes the parallel case, v = 0 -> I).
  const at::Tensor denominator = at::where(opposite, at::ones_like(c), 1 + c);
  const at::Tensor K = SkewMatrix(v);
  const at::Tensor closed =
      Eye3(a) + K + at::matmul(K, K) / denominator.unsqueeze(-1).unsqueeze(-1);
  // Most calls have no pair near opposite: the second form (half the work) is skipped.
  if (!opposite.any().item<bool>()) return closed;

  // Axis-angle form near the opposite direction; exactly opposite vectors have no
  // cross product, so a fixed perpendicular axis is used.
  const at::Tensor has_axis = (sin_angle > 1e-7).unsqueeze(-1);
  const at::Tensor axis = at::where(has_axis, SafeNormalize(v), Perpendicular(a));
  const at::Tensor near_opposite = AxisAngleRotation(axis, c, sin_angle);

  return at::where(opposite.unsqueeze(-1).unsqueeze(-1), near_opposite, closed);
}

at::Tensor TwistRotation(const at::Tensor& axis, const at::Tensor& cos_sin) {
  TORCH_CHECK(cos_sin.size(-1) == 2, "TwistRotation expects (..., 2) cos/sin, got ",
              cos_sin.sizes());
  const at::Tensor cs = SafeNormalize(cos_sin);
  const at::Tensor zero_pair = (SafeNorm(cos_sin) == 0);
  const at::Tensor c = at::where(zero_pair, at::ones_like(cs.select(-1, 0)), cs.select(-1, 0));
  return AxisAngleRotation(SafeNormalize(axis), c, cs.select(-1, 1));
}

at::Tensor RelativeTwist(const at::Tensor& source_cos_sin, const at::Tensor& target_cos_sin) {
  const at::Tensor s = SafeNormalize(source_cos_sin);
  const at::Tensor t = SafeNormalize(target_cos_sin);
  const at::Tensor cs = s.select(-1, 0), ss = s.select(-1, 1);
  const at::Tensor ct = t.select(-1, 0), st = t.select(-1, 1);
  // cos(t - s) = ct cs + st ss;  sin(t - s) = st cs - ct ss.
  return at::stack({ct * cs + st * ss, st * cs - ct * ss}, -1);
}

at::Tensor TwistAngle(const at::Tensor& R, const at::Tensor& axis) {
  const at::Tensor u = SafeNormalize(axis);
  const at::Tensor swing = SwingRotation(u, at::matmul(R, u.unsqueeze(-1)).squeeze(-1));
  const at::Tensor twist = at::matmul(swing.transpose(-1, -2), R);
  // A rotation about u by phi has skew part sin(phi) [u]x and trace 1 + 2 cos(phi).
  return at::atan2((SkewVector(twist) * u).sum(-1), CosAngle(twist));
}

at::Tensor RotationAngle(const at::Tensor& R) {
  return at::atan2(SafeNorm(SkewVector(R)), CosAngle(R));
}

at::Tensor KabschRotation(const at::Tensor& a, const at::Tensor& b) {
  TORCH_CHECK(a.sizes() == b.sizes() && a.size(-1) == 3,
              "KabschRotation expects matching (..., P, 3) point sets, got ", a.sizes(),
              " and ", b.sizes());
  // H = sum_p a_p b_p^T = U S V^T; R = V diag(1, 1, d) U^T with d fixing reflections.
  const at::Tensor H = at::matmul(a.transpose(-1, -2), b);
  at::Tensor U, S, Vh;
  std::tie(U, S, Vh) = at::linalg_svd(H, /*full_matrices=*/false);
  const at::Tensor V = Vh.transpose(-1, -2);
  const at::Tensor det = at::linalg_det(at::matmul(V, U.transpose(-1, -2)));
  const at::Tensor ones = at::ones_like(det);
  const at::Tensor d = at::where(det < 0, -ones, ones);
  const at::Tensor D = at::diag_embed(at::stack({ones, ones, d}, -1));
  return at::matmul(at::matmul(V, D), U.transpose(-1, -2));
}

}  // namespace posetransfer::pipeline
