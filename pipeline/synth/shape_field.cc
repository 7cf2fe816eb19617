#include "pipeline/synth/shape_field.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace posetransfer::pipeline::synth {
namespace {

// Polynomial smooth minimum: equals min(a, b) when |a - b| >= k.
double SmoothMin(double a, double b, double k) {
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k * 0.25;
}

}  // namespace

double Primitive::Evaluate(const Eigen::Vector3d& p) const {
  switch (kind) {
    case Kind::kTaperedCapsule: {
      const Eigen::Vector3d ab = b - a;
      const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-12), 0.0, 1.0);
      return (p - (a + t * ab)).norm() - (radius_a + t * (radius_b - radius_a));
    }
    case Kind::kEllipsoid: {
      const Eigen::Vector3d q = rotation.transpose() * (p - a);
      const double k = q.cwiseQuotient(radii).norm();
      return (k - 1.0) * radii.minCoeff();
    }
    case Kind::kRoundedBox: {
      const Eigen::Vector3d q =
          (rotation.transpose() * (p - a)).cwiseAbs() - radii + Eigen::Vector3d::Constant(radius_a);
      return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0) - radius_a;
    }
    case Kind::kTorus: {
      const Eigen::Vector3d q = rotation.transpose() * (p - a);
      const double ring = std::hypot(q.x(), q.z()) - radii.x();
      return std::hypot(ring, q.y()) - radius_a;
    }
  }
  return std::numeric_limits<double>::infinity();
}

double ShapeField::Evaluate(const Eigen::Vector3d& p) const {
  double d = std::numeric_limits<double>::infinity();
  for (const Primitive& part : parts) {
    const double v = part.Evaluate(p);
    d = std::isinf(d) ? v : SmoothMin(d, v, blend);
  }
  return d;
}

int ShapeField::Owner(const Eigen::Vector3d& p) const {
  int best = 0;
  double best_value = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < parts.size(); ++i) {
    const double v = parts[i].Evaluate(p);
    if (v < best_value) {
      best_value = v;
      best = static_cast<int>(i);
    }
  }
  return best;
}

Eigen::AlignedBox3d ShapeField::Bounds(double margin) const {
  Eigen::AlignedBox3d box;
  for (const Primitive& part : parts) {
    double reach = 0.0;
    switch (part.kind) {
      case Primitive::Kind::kTaperedCapsule:
        reach = std::max(part.radius_a, part.radius_b);
        box.extend(part.b + Eigen::Vector3d::Constant(reach));
        box.extend(part.b - Eigen::Vector3d::Constant(reach));
        break;
      case Primitive::Kind::kEllipsoid:
      case Primitive::Kind::kRoundedBox:
        reach = part.radii.norm();
        break;
      case Primitive::Kind::kTorus:
        reach = part.radii.x() + part.radius_a;
        break;
    }
    box.extend(part.a + Eigen::Vector3d::Constant(reach));
    box.extend(part.a - Eigen::Vector3d::Constant(reach));
  }
  box.min() -= Eigen::Vector3d::Constant(margin);
  box.max() += Eigen::Vector3d::Constant(margin);
  return box;
}

namespace {

Primitive Make(Primitive::Kind kind, const Eigen::Vector3d& a, int joint,
               const Eigen::Matrix3d& rotation) {
  Primitive p;
  p.kind = kind;
  p.a = a;
  p.joint = joint;
  p.rotation = rotation;
  return p;
}

}  // namespace

Primitive TaperedCapsule(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double ra,
                         double rb, int joint) {
  Primitive p = Make(Primitive::Kind::kTaperedCapsule, a, joint, Eigen::Matrix3d::Identity());
  p.b = b;
  p.radius_a = ra;
  p.radius_b = rb;
  return p;
}

Primitive Ellipsoid(const Eigen::Vector3d& center, const Eigen::Vector3d& radii, int joint,
                    const Eigen::Matrix3d& rotation) {
  Primitive p = Make(Primitive::Kind::kEllipsoid, center, joint, rotation);
  p.radii = radii;
  return p;
}

Primitive RoundedBox(const Eigen::Vector3d& center, const Eigen::Vector3d& half_sizes,
                     double rounding, int joint, const Eigen::Matrix3d& rotation) {
  Primitive p = Make(Primitive::Kind::kRoundedBox, center, joint, rotation);
  p.radii = half_sizes;
  p.radius_a = rounding;
  return p;
}

Primitive Torus(const Eigen::Vector3d& center, double ring, double tube, int joint,
                const Eigen::Matrix3d& rotation) {
  Primitive p = Make(Primitive::Kind::kTorus, center, joint, rotation);
  p.radii = Eigen::Vector3d(ring, 0.0, 0.0);
  p.radius_a = tube;
  return p;
}

}  // namespace posetransfer::pipeline::synth
