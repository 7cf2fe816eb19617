// Implicit body shapes: signed-distance-like fields of tapered capsules, ellipsoids,
// rounded boxes and tori, combined with a smooth union into one surface (negative
// inside). Each primitive names the joint whose bone it belongs to, which the skinning
// weights use. Units: metres, the character's rest frame.
#ifndef POSETRANSFER_PIPELINE_SYNTH_SHAPE_FIELD_H_
#define POSETRANSFER_PIPELINE_SYNTH_SHAPE_FIELD_H_

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace posetransfer::pipeline::synth {

struct Primitive {
  enum class Kind { kTaperedCapsule, kEllipsoid, kRoundedBox, kTorus };
  Kind kind = Kind::kEllipsoid;
  Eigen::Vector3d a = Eigen::Vector3d::Zero();  // capsule start / centre
  Eigen::Vector3d b = Eigen::Vector3d::Zero();  // capsule end
  double radius_a = 0.0, radius_b = 0.0;        // capsule radii; box rounding; torus tube
  Eigen::Vector3d radii = Eigen::Vector3d::Ones();  // ellipsoid radii; box half sizes;
                                                    // torus: x = ring radius
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // local -> rest frame
  int joint = 0;  // the joint whose bone (joint -> primary child) this part follows

  /// Field value at `p`: < 0 inside, ~distance to the surface near it.
  double Evaluate(const Eigen::Vector3d& p) const;
};

/// Parts blended into one smooth surface with blend radius `blend` (metres).
struct ShapeField {
  std::vector<Primitive> parts;
  double blend = 0.03;

  double Evaluate(const Eigen::Vector3d& p) const;
  /// Index of the part with the smallest field value at `p` (the part p belongs to).
  int Owner(const Eigen::Vector3d& p) const;
  /// Axis-aligned bounds of all parts, each side padded by `margin`.
  Eigen::AlignedBox3d Bounds(double margin) const;
};

Primitive TaperedCapsule(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double ra,
                         double rb, int joint);
Primitive Ellipsoid(const Eigen::Vector3d& center, const Eigen::Vector3d& radii, int joint,
                    const Eigen::Matrix3d& rotation = Eigen::Matrix3d::Identity());
Primitive RoundedBox(const Eigen::Vector3d& center, const Eigen::Vector3d& half_sizes,
                     double rounding, int joint,
                     const Eigen::Matrix3d& rotation = Eigen::Matrix3d::Identity());
/// A ring of radius `ring` and tube radius `tube` around the local Y axis.
Primitive Torus(const Eigen::Vector3d& center, double ring, double tube, int joint,
                const Eigen::Matrix3d& rotation = Eigen::Matrix3d::Identity());

}  // namespace posetransfer::pipeline::synth

#endif  // POSETRANSFER_PIPELINE_SYNTH_SHAPE_FIELD_H_
