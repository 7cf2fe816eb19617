#include "pipeline/synth/character.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "pipeline/skeleton/standard_trees.h"
#include "pipeline/synth/isosurface.h"
#include "pipeline/synth/shape_field.h"

namespace posetransfer::pipeline::synth {
namespace {

using Eigen::Vector3d;

double Uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}
bool Chance(std::mt19937_64& rng, double p) { return Uniform(rng, 0.0, 1.0) < p; }

Vector3d J(const Joints& joints, int j) { return joints.row(j).transpose(); }

// A part meshed on its own (an accessory), rigidly attached to one joint.
struct Accessory {
  ShapeField field;
  int joint = 0;
};

struct Design {
  ShapeField body;
  std::vector<Accessory> accessories;
  std::vector<std::string> traits;
  double thinnest = 0.02;  // smallest part radius, sets the grid spacing
};

// `style` draws the stylised variations of game characters (bulky or armoured builds,
// big heads, no head) from its own stream, so the other draws of a seed stay as they were.
Design HumanoidDesign(const Joints& joints, double height, std::mt19937_64& rng,
                      std::mt19937_64& style) {
  const double s = height / 1.7;
  double girth = Uniform(rng, 0.8, 1.3), arms = Uniform(rng, 0.8, 1.25),
         legs = Uniform(rng, 0.85, 1.2), belly = Uniform(rng, 0.0, 1.0),
         chest = Uniform(rng, 0.85, 1.2), head = Uniform(rng, 0.85, 1.2),
         hips = Uniform(rng, 0.85, 1.3);
  Design d;
  if (Chance(style, 0.35)) {  // thick limbs and torso, as armoured or cartoon characters
    const double bulk = Uniform(style, 1.4, 2.0);
    girth *= std::sqrt(bulk);
    chest *= std::sqrt(bulk);
    arms *= bulk;
    legs *= bulk;
    d.traits.push_back("bulky");
  }
  const bool headless = Chance(style, 0.12);
  if (!headless && Chance(style, 0.2)) {
    head *= Uniform(style, 1.35, 1.8);
    d.traits.push_back("big_head");
  }
  const bool armour = Chance(style, 0.3);
  ShapeField& f = d.body;
  f.blend = 0.035 * s;
  f.parts.push_back(Ellipsoid(J(joints, 0) + Vector3d(0, 0.02, -0.01) * s,
                              Vector3d(0.15 * hips, 0.11, 0.10 * girth) * s, 0));
  f.parts.push_back(Ellipsoid((J(joints, 3) + J(joints, 6)) / 2 + Vector3d(0, 0, 0.015 + 0.03 * belly) * s,
                              Vector3d(0.13 * girth, 0.12, (0.085 + 0.05 * belly) * girth) * s, 3));
  f.parts.push_back(Ellipsoid((J(joints, 6) + J(joints, 9)) / 2 + Vector3d(0, 0.02, 0) * s,
                              Vector3d(0.15 * chest, 0.13, 0.095 * chest * girth) * s, 6));
  f.parts.push_back(Ellipsoid(J(joints, 9) + Vector3d(0, 0.03, -0.01) * s,
                              Vector3d(0.17 * chest, 0.07, 0.08 * girth) * s, 9));
  f.parts.push_back(TaperedCapsule(J(joints, 12), J(joints, 15), 0.05 * s, 0.045 * s, 12));
  const double head_r = 0.1 * head * s;
  if (headless) {
    d.traits.push_back("headless");
  } else {
    f.parts.push_back(Ellipsoid(J(joints, 15) + Vector3d(0, 0.75 * head_r, 0.1 * head_r),
                                Vector3d(0.85, 1.1, 0.95) * head_r, 15));
  }
  const bool sleeves = Chance(rng, 0.2);
  for (int side = 0; side < 2; ++side) {
    const double x = side == 0 ? 1.0 : -1.0;
    f.parts.push_back(TaperedCapsule(J(joints, 13 + side), J(joints, 16 + side),
                                     0.045 * s, 0.05 * s * arms, 13 + side));
    f.parts.push_back(TaperedCapsule(J(joints, 16 + side), J(joints, 18 + side),
                                     0.055 * s * arms, 0.044 * s * arms, 16 + side));
    f.parts.push_back(TaperedCapsule(J(joints, 18 + side), J(joints, 20 + side),
                                     0.043 * s * arms, sleeves ? 0.08 * s : 0.034 * s * arms,
                                     18 + side));
    f.parts.push_back(Ellipsoid(J(joints, 20 + side) + Vector3d(0.055 * x, 0, 0) * s,
                                Vector3d(0.06, 0.02, 0.042) * s, 20 + side));
    f.parts.push_back(TaperedCapsule(J(joints, 1 + side), J(joints, 4 + side),
                                     0.078 * s * legs, 0.053 * s * legs, 1 + side));
    f.parts.push_back(TaperedCapsule(J(joints, 4 + side), J(joints, 7 + side),
                                     0.053 * s * legs, 0.036 * s, 4 + side));
    f.parts.push_back(TaperedCapsule(J(joints, 7 + side), J(joints, 10 + side),
                                     0.04 * s, 0.032 * s, 7 + side));
    f.parts.push_back(Ellipsoid(J(joints, 10 + side) + Vector3d(0, -0.005, 0.03) * s,
                                Vector3d(0.04, 0.025, 0.055) * s, 10 + side));
    if (armour) {
      // Boots and gauntlets widen the body's ends; shoulder plates are separate meshes.
      f.parts.push_back(TaperedCapsule(J(joints, 7 + side) + Vector3d(0, 0.08, 0) * s,
                                       J(joints, 10 + side), 0.085 * s * legs, 0.065 * s,
                                       7 + side));
      f.parts.push_back(
          TaperedCapsule(J(joints, 18 + side) + 0.4 * (J(joints, 20 + side) - J(joints, 18 + side)),
                         J(joints, 20 + side), 0.055 * s * arms, 0.075 * s * arms, 18 + side));
      Accessory plate;
      plate.joint = 16 + side;
      plate.field.parts.push_back(Ellipsoid(J(joints, 16 + side) + Vector3d(0.01 * x, 0.045, 0) * s,
                                            Vector3d(0.13, 0.065, 0.12) * s * std::sqrt(arms),
                                            16 + side));
      d.accessories.push_back(plate);
    }
  }
  if (armour) d.traits.push_back("armour");
  if (sleeves) d.traits.push_back("wide_sleeves");
  if (Chance(rng, 0.25)) {  // a skirt flaring from the waist to above the knees
    const Vector3d knee = (J(joints, 4) + J(joints, 5)) / 2;
    const Vector3d hem = J(joints, 0) + Uniform(rng, 0.5, 0.75) * (knee - J(joints, 0));
    f.parts.push_back(TaperedCapsule(J(joints, 0) + Vector3d(0, 0.06, 0) * s, hem,
                                     0.15 * s * hips, Uniform(rng, 0.2, 0.27) * s, 0));
    d.traits.push_back("skirt");
  } else if (Chance(rng, 0.2)) {  // coat tails hanging behind the thighs
    f.parts.push_back(RoundedBox(J(joints, 0) + Vector3d(0, -0.17, -0.1) * s,
                                 Vector3d(0.15, 0.19, 0.018) * s, 0.012 * s, 0));
    d.traits.push_back("coat_tails");
  }
  if (Chance(rng, 0.25) && !headless) {  // a hat over the top of the head: crown and brim
    Accessory hat;
    hat.joint = 15;
    const Vector3d top = J(joints, 15) + Vector3d(0, 1.7 * head_r, 0.1 * head_r);
    hat.field.blend = 0.01 * s;
    hat.field.parts.push_back(RoundedBox(top + Vector3d(0, 0.02, 0) * s,
                                         Vector3d(0.95 * head_r, 0.06 * s, 0.95 * head_r),
                                         0.02 * s, 15));
    hat.field.parts.push_back(RoundedBox(top + Vector3d(0, -0.035, 0) * s,
                                         Vector3d(1.5 * head_r, 0.008 * s, 1.5 * head_r),
                                         0.006 * s, 15));
    d.accessories.push_back(hat);
    d.traits.push_back("hat");
  }
  if (Chance(rng, 0.25)) {  // a backpack a little behind the upper back
    Accessory pack;
    pack.joint = 9;
    const double back = 0.095 * chest * girth * s;
    pack.field.parts.push_back(
        RoundedBox((J(joints, 6) + J(joints, 9)) / 2 + Vector3d(0, 0, -(back + 0.075 * s)),
                   Vector3d(0.12, 0.16, 0.05) * s, 0.025 * s, 9));
    d.accessories.push_back(pack);
    d.traits.push_back("backpack");
  }
  d.thinnest = 0.02 * s;
  return d;
}

Design QuadrupedDesign(const Joints& joints, double size, std::mt19937_64& rng,
                       std::mt19937_64& style) {
  const double s = size;  // body scale from the spine length
  double girth = Uniform(rng, 0.75, 1.35), legs = Uniform(rng, 0.8, 1.3),
         belly = Uniform(rng, 0.0, 1.0), head = Uniform(rng, 0.8, 1.3),
         tail = Uniform(rng, 0.6, 1.5);
  Design d;
  if (Chance(style, 0.3)) {  // a heavy build: thick trunk and legs
    const double bulk = Uniform(style, 1.25, 1.6);
    girth *= bulk;
    legs *= std::sqrt(bulk);
    d.traits.push_back("bulky");
  }
  if (Chance(style, 0.2)) {
    head *= Uniform(style, 1.3, 1.7);
    d.traits.push_back("big_head");
  }
  ShapeField& f = d.body;
  f.blend = 0.04 * s;
  const double r = 0.13 * girth * s;
  // The trunk: one tapered capsule per spine bone, a belly under the middle and a deeper
  // chest in front.
  f.parts.push_back(TaperedCapsule(J(joints, 0), J(joints, 1), 0.9 * r, 0.95 * r, 0));
  f.parts.push_back(TaperedCapsule(J(joints, 1), J(joints, 2), 0.95 * r, r, 1));
  f.parts.push_back(TaperedCapsule(J(joints, 2), J(joints, 3), r, 1.05 * r, 2));
  f.parts.push_back(Ellipsoid(J(joints, 2) + Vector3d(0, -(0.2 + 0.3 * belly) * r, 0),
                              Vector3d(0.95 * r, (0.8 + 0.25 * belly) * r, 1.8 * r), 1));
  f.parts.push_back(Ellipsoid(J(joints, 3) + Vector3d(0, -0.15 * r, 0),
                              Vector3d(1.0 * r, 1.15 * r, 1.1 * r), 3));
  f.parts.push_back(TaperedCapsule(J(joints, 3) + Vector3d(0, 0.02, 0) * s, J(joints, 4),
                                   0.7 * r, 0.5 * r, 3));
  f.parts.push_back(TaperedCapsule(J(joints, 4), J(joints, 5), 0.5 * r, 0.45 * r, 4));
  const double hr = 0.08 * head * s;
  f.parts.push_back(Ellipsoid(J(joints, 5) + Vector3d(0, 0.2 * hr, 0.3 * hr),
                              Vector3d(0.9, 0.9, 1.1) * hr, 5));
  f.parts.push_back(TaperedCapsule(J(joints, 5) + Vector3d(0, 0, 0.5 * hr), J(joints, 6),
                                   0.6 * hr, 0.4 * hr, 5));
  for (int side = 0; side < 2; ++side) {  // ears
    const double x = side == 0 ? 1.0 : -1.0;
    f.parts.push_back(Ellipsoid(J(joints, 5) + Vector3d(0.55 * x, 0.95, 0.1) * hr,
                                Vector3d(0.18, 0.4, 0.12) * hr, 5));
  }
  const double tr = std::max(0.035 * s * tail, 0.012 * s);
  f.parts.push_back(TaperedCapsule(J(joints, 7), J(joints, 8), tr, 0.8 * tr, 7));
  f.parts.push_back(TaperedCapsule(J(joints, 8), J(joints, 9), 0.8 * tr, 0.6 * tr, 8));
  f.parts.push_back(TaperedCapsule(J(joints, 9), J(joints, 9) + 0.6 * (J(joints, 9) - J(joints, 8)),
                                   0.6 * tr, 0.45 * tr, 9));
  const double lr = 0.045 * s * legs * girth;
  for (int leg : {10, 14, 18, 22}) {
    const bool front = leg < 18;
    f.parts.push_back(TaperedCapsule(J(joints, leg), J(joints, leg + 1),
                                     (front ? 1.2 : 1.5) * lr, 0.85 * lr, leg));
    f.parts.push_back(TaperedCapsule(J(joints, leg + 1), J(joints, leg + 2), 0.8 * lr,
                                     0.6 * lr, leg + 1));
    f.parts.push_back(TaperedCapsule(J(joints, leg + 2), J(joints, leg + 3), 0.55 * lr,
                                     0.5 * lr, leg + 2));
    f.parts.push_back(Ellipsoid(J(joints, leg + 3) + Vector3d(0, 0.3 * lr, 0.4 * lr),
                                Vector3d(0.75, 0.45, 1.0) * lr, leg + 3));
  }
  if (Chance(rng, 0.25)) {  // a loose blanket over the back
    f.parts.push_back(RoundedBox(J(joints, 2) + Vector3d(0, 0.9 * r, 0),
                                 Vector3d(1.25 * r, 0.03 * s, 1.4 * r), 0.015 * s, 1));
    d.traits.push_back("blanket");
  }
  if (Chance(rng, 0.3)) {  // a collar around the neck
    Accessory collar;
    collar.joint = 4;
    const Vector3d axis = (J(joints, 5) - J(joints, 4)).normalized();
    const Eigen::Matrix3d R =
        Eigen::Quaterniond::FromTwoVectors(Vector3d::UnitY(), axis).toRotationMatrix();
    collar.field.parts.push_back(Torus(J(joints, 4) + 0.1 * (J(joints, 5) - J(joints, 4)),
                                       0.62 * r, 0.1 * r, 4, R));
    d.accessories.push_back(collar);
    d.traits.push_back("collar");
  }
  d.thinnest = std::min(0.45 * tr, 0.5 * lr);
  return d;
}

// Distance from p to the bone of joint k: the segment k -> primary child, or for a
// leaf the segment continuing its parent's bone (kLeafBoneExtension).
double BoneDistance(const KinematicTree& tree, const Joints& joints, int k, const Vector3d& p) {
  const Vector3d a = J(joints, k);
  const Vector3d b = tree.is_leaf(k)
                         ? Vector3d(a + kLeafBoneExtension * (a - J(joints, tree.parents()[k])))
                         : J(joints, tree.primary_child()[k]);
  const Vector3d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-12), 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

// Skinning weights of body vertices: each vertex belongs to the part nearest to it and
// blends that part's bone with the neighbouring bones in the tree by inverse distance.
AttributeValues BodyWeights(const KinematicTree& tree, const Joints& joints,
                            const ShapeField& body, const Vertices& V, double scale) {
  const int k = tree.num_joints();
  AttributeValues W = AttributeValues::Zero(V.rows(), k);
  const double eps = std::pow(0.03 * scale, 2);
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    const Vector3d p = V.row(i).transpose().cast<double>();
    const int bone = body.parts[body.Owner(p)].joint;
    std::vector<int> candidates = tree.children()[bone];
    candidates.push_back(bone);
    if (bone > 0) candidates.push_back(tree.parents()[bone]);
    double total = 0.0;
    for (int c : candidates) {
      const double d = BoneDistance(tree, joints, c, p);
      const double w = (c == bone ? 1.5 : 1.0) / std::pow(d * d + eps, 2);
      W(i, c) = static_cast<float>(w);
      total += w;
    }
    W.row(i) /= static_cast<float>(total);
    // Drop negligible influences, as real rigs do, and renormalise.
    for (int c = 0; c < k; ++c) {
      if (W(i, c) < 0.02f) W(i, c) = 0.0f;
    }
    W.row(i) /= W.row(i).sum();
  }
  return W;
}

RestMesh MeshDesign(const KinematicTree& tree, const Joints& joints, const Design& design,
                    const Mesh& body_dense, const std::vector<Mesh>& accessories_dense,
                    int64_t target_vertices, double scale, uint64_t seed) {
  // Accessories get a share of the budget by their dense size.
  int64_t dense_total = body_dense.num_vertices();
  for (const Mesh& m : accessories_dense) dense_total += m.num_vertices();
  RestMesh out;
  out.mesh = SimplifyMesh(body_dense,
                          target_vertices * body_dense.num_vertices() / dense_total, seed);
  out.weights = BodyWeights(tree, joints, design.body, out.mesh.V, scale);
  for (size_t a = 0; a < accessories_dense.size(); ++a) {
    const Mesh part = SimplifyMesh(
        accessories_dense[a],
        std::max<int64_t>(60, target_vertices * accessories_dense[a].num_vertices() / dense_total),
        seed + 1 + a);
    AttributeValues w = AttributeValues::Zero(part.num_vertices(), tree.num_joints());
    w.col(design.accessories[a].joint).setOnes();
    out.mesh = ConcatenateMeshes(out.mesh, part);
    AttributeValues all(out.weights.rows() + w.rows(), tree.num_joints());
    all << out.weights, w;
    out.weights = std::move(all);
  }
  return out;
}

}  // namespace

Character BuildCharacter(const KinematicTree& tree, const std::string& id, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::mt19937_64 style(seed ^ 0x9e3779b97f4a7c15ULL);
  Character c;
  c.id = id;
  c.tree = &tree;
  const bool humanoid = IsHumanoid(tree);
  c.rest_joints = RestJoints(tree, SampleLengths(tree, rng));
  const double scale = humanoid ? (c.rest_joints.col(1).maxCoeff() / 1.55)
                                : (c.rest_joints(3, 2) - c.rest_joints(0, 2)) / 0.8;
  Design design = humanoid ? HumanoidDesign(c.rest_joints, scale * 1.7, rng, style)
                           : QuadrupedDesign(c.rest_joints, scale, rng, style);
  c.traits = design.traits;

  const double spacing = std::max(design.thinnest / 1.6, 0.004 * scale);
  auto dense = [&](const ShapeField& field) {
    return ExtractIsosurface([&](const Vector3d& p) { return field.Evaluate(p); },
                             field.Bounds(2 * spacing), spacing);
  };
  const Mesh body = dense(design.body);
  std::vector<Mesh> accessories;
  for (const Accessory& a : design.accessories) accessories.push_back(dense(a.field));

  const int64_t train_vertices = std::uniform_int_distribution<int64_t>(1000, 3000)(rng);
  const int64_t test_vertices = std::uniform_int_distribution<int64_t>(5000, 12000)(rng);
  c.train = MeshDesign(tree, c.rest_joints, design, body, accessories, train_vertices, scale,
                       seed * 2 + 1);
  c.test = MeshDesign(tree, c.rest_joints, design, body, accessories, test_vertices, scale,
                      seed * 2 + 2);

  // Stand on the floor: shift joints and both meshes so the lowest vertex is at y = 0.
  const float floor = c.test.mesh.V.col(1).minCoeff();
  c.rest_joints.col(1).array() -= floor;
  c.train.mesh.V.col(1).array() -= floor;
  c.test.mesh.V.col(1).array() -= floor;
  if (humanoid) {
    // Keep the body (hat aside) within the 1.4-2.0 m range of human heights.
    const double body_height = body.V.col(1).maxCoeff() - body.V.col(1).minCoeff();
    const double factor = std::clamp(body_height, 1.4, 2.0) / body_height;
    c.rest_joints *= factor;
    c.train.mesh.V *= static_cast<float>(factor);
    c.test.mesh.V *= static_cast<float>(factor);
  }
  c.height = c.test.mesh.V.col(1).maxCoeff();
  return c;
}

}  // namespace posetransfer::pipeline::synth
