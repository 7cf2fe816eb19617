#include "pipeline/synth/rest_skeleton.h"

#include <cmath>

#include "pipeline/skeleton/standard_trees.h"

namespace posetransfer::pipeline::synth {
namespace {

double Uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

}  // namespace

Joints RestDirections(const KinematicTree& tree) {
  const int k = tree.num_joints();
  Joints d = Joints::Zero(k, 3);
  auto set = [&](int j, double x, double y, double z) {
    d.row(j) = Eigen::RowVector3d(x, y, z).normalized();
  };
  if (IsHumanoid(tree)) {
    // T-pose: legs straight down, spine and neck up, arms along +-X, feet forward.
    for (int side = 0; side < 2; ++side) {
      const double s = side == 0 ? 1.0 : -1.0;  // left (+X), right (-X)
      set(1 + side, 0.75 * s, -0.66, 0.0);        // hips
      set(4 + side, 0.0, -1.0, 0.0);              // knees
      set(7 + side, 0.0, -1.0, 0.0);              // ankles
      set(10 + side, 0.0, -0.45, 0.89);           // feet (toes)
      set(13 + side, 0.6 * s, 0.8, 0.0);          // collars
      set(16 + side, s, 0.0, 0.0);                // shoulders
      set(18 + side, s, 0.0, 0.0);                // elbows
      set(20 + side, s, 0.0, 0.0);                // wrists
      set(22 + side, s, 0.0, 0.0);                // hands
    }
    for (int j : {3, 6, 9, 12, 15}) set(j, 0.0, 1.0, 0.0);  // spine, neck, head
  } else {
    // Standing on four straight legs, spine along +Z, neck up and forward, tail back.
    for (int j : {1, 2, 3}) set(j, 0.0, 0.0, 1.0);
    set(4, 0.0, 0.5, 0.87);    // neck
    set(5, 0.0, 0.55, 0.84);   // head
    set(6, 0.0, -0.35, 0.94);  // muzzle
    set(7, 0.0, 0.35, -0.94);  // tail1
    set(8, 0.0, 0.0, -1.0);
    set(9, 0.0, -0.35, -0.94);
    for (int side = 0; side < 2; ++side) {
      const double s = side == 0 ? 1.0 : -1.0;
      const int front = 10 + 4 * side, back = 18 + 4 * side;
      set(front, 0.55 * s, -0.83, 0.0);      // shoulder
      set(front + 1, 0.0, -0.97, -0.24);     // elbow
      set(front + 2, 0.0, -1.0, 0.05);       // wrist
      set(front + 3, 0.0, -0.6, 0.8);        // paw (toe)
      set(back, 0.55 * s, -0.83, 0.0);       // hip
      set(back + 1, 0.0, -0.95, 0.3);        // knee
      set(back + 2, 0.0, -0.95, -0.3);       // ankle (hock)
      set(back + 3, 0.0, -0.6, 0.8);         // paw
    }
  }
  return d;
}

Joints RestJoints(const KinematicTree& tree, const std::vector<double>& lengths) {
  const Joints d = RestDirections(tree);
  Joints J = Joints::Zero(tree.num_joints(), 3);
  J(0, 1) = lengths[0];
  for (int j = 1; j < tree.num_joints(); ++j) {
    J.row(j) = J.row(tree.parents()[j]) + lengths[j] * d.row(j);
  }
  return J;
}

std::vector<double> SampleLengths(const KinematicTree& tree, std::mt19937_64& rng) {
  std::vector<double> L(tree.num_joints(), 0.0);
  if (IsHumanoid(tree)) {
    const double height = Uniform(rng, 1.4, 2.0);
    const double leg_ratio = Uniform(rng, 0.9, 1.1);    // long or short legs
    const double arm_ratio = Uniform(rng, 0.9, 1.12);
    const double width = Uniform(rng, 0.85, 1.2);        // shoulders
    const double hips = Uniform(rng, 0.85, 1.25);
    const double neck = Uniform(rng, 0.8, 1.25);
    // Offsets for a 1.0 m character; the leg chain plus torso and head sum to ~1.0.
    const double thigh = 0.245 * leg_ratio, shin = 0.235 * leg_ratio;
    const double spine = 1.0 - 0.04 - (thigh + shin) - 0.12 * neck - 0.11;
    for (int s = 0; s < 2; ++s) {
      L[1 + s] = 0.072 * hips;
      L[4 + s] = thigh;
      L[7 + s] = shin;
      L[10 + s] = 0.075;
      L[13 + s] = 0.07 * width;
      L[16 + s] = 0.06 * width;
      L[18 + s] = 0.16 * arm_ratio;
      L[20 + s] = 0.145 * arm_ratio;
      L[22 + s] = 0.05;
    }
    L[3] = 0.30 * spine;
    L[6] = 0.33 * spine;
    L[9] = 0.12 * spine;
    L[12] = 0.25 * spine;
    L[15] = 0.12 * neck * 0.55;
    // Pelvis height: ankle 0.04 above the floor, plus shin, thigh and the hip drop.
    L[0] = 0.04 + shin + thigh + 0.66 * L[1];
    for (double& l : L) l *= height;
  } else {
    const double size = Uniform(rng, 0.5, 1.7);           // body length in metres
    const double legs = Uniform(rng, 0.7, 1.3);
    const double neck = Uniform(rng, 0.6, 1.5);
    const double tail = Uniform(rng, 0.3, 1.6);
    const double head = Uniform(rng, 0.8, 1.3);
    const double body = 1.0 / 3.0;
    L[1] = L[2] = L[3] = body * Uniform(rng, 0.9, 1.1) * 0.8;
    L[4] = 0.22 * neck;
    L[5] = 0.12 * neck;
    L[6] = 0.14 * head;
    L[7] = 0.12 * tail;
    L[8] = 0.12 * tail;
    L[9] = 0.12 * tail;
    for (int s = 0; s < 2; ++s) {
      L[10 + 4 * s] = 0.08;
      L[11 + 4 * s] = 0.22 * legs;
      L[12 + 4 * s] = 0.2 * legs;
      L[13 + 4 * s] = 0.06;
      L[18 + 4 * s] = 0.08;
      L[19 + 4 * s] = 0.2 * legs;
      L[20 + 4 * s] = 0.2 * legs;
      L[21 + 4 * s] = 0.06;
    }
    // Hip height: paw tip 0.0, so sum the vertical parts of the back leg.
    L[0] = 0.83 * L[18] + 0.95 * L[19] + 0.95 * L[20] + 0.6 * L[21] + 0.02;
    for (double& l : L) l *= size;
  }
  return L;
}

}  // namespace posetransfer::pipeline::synth
