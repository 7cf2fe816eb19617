#include "pipeline/synth/poses.h"

#include <cmath>
#include <map>

#include <Eigen/Geometry>

#include "absl/strings/str_format.h"
#include "pipeline/skeleton/standard_trees.h"

namespace posetransfer::pipeline::synth {
namespace {

struct Range {
  double lo = 0, hi = 0;
};
// Limits of one joint about the rest frame's X, Y and Z axes, in degrees.
struct Limits {
  Range x, y, z;
};

// Mirror of a left-side limit for the right side (X is the lateral axis: rotations about
// Y and Z change sign).
Limits Mirror(const Limits& l) {
  return {l.x, {-l.y.hi, -l.y.lo}, {-l.z.hi, -l.z.lo}};
}

std::map<int, Limits> JointLimits(const KinematicTree& tree) {
  std::map<int, Limits> m;
  if (IsHumanoid(tree)) {
    m[0] = {{-10, 10}, {-180, 180}, {-8, 8}};
    for (int j : {3, 6, 9}) m[j] = {{-8, 15}, {-12, 12}, {-8, 8}};
    m[12] = {{-20, 30}, {-40, 40}, {-15, 15}};
    const Limits hip{{-100, 25}, {-30, 30}, {-10, 45}}, knee{{0, 140}, {-5, 5}, {0, 0}},
        ankle{{-25, 35}, {-10, 10}, {-15, 15}}, collar{{-10, 10}, {-15, 15}, {-10, 15}},
        shoulder{{-50, 50}, {-90, 35}, {-85, 60}}, elbow{{-60, 60}, {-145, 0}, {-5, 5}},
        wrist{{-20, 20}, {-30, 30}, {-40, 40}};
    const std::pair<int, Limits> left[] = {{1, hip},      {4, knee},      {7, ankle},
                                           {13, collar},  {16, shoulder}, {18, elbow},
                                           {20, wrist}};
    for (const auto& [j, l] : left) {
      m[j] = l;
      m[j + 1] = Mirror(l);
    }
  } else {
    m[0] = {{-10, 10}, {-180, 180}, {-8, 8}};
    for (int j : {1, 2, 3}) m[j] = {{-8, 8}, {-12, 12}, {-6, 6}};
    m[4] = {{-35, 30}, {-35, 35}, {-10, 10}};
    m[5] = {{-25, 25}, {-25, 25}, {-10, 10}};
    for (int j : {7, 8}) m[j] = {{-40, 40}, {-45, 45}, {-10, 10}};
    const Limits shoulder{{-45, 35}, {-8, 8}, {-8, 12}}, elbow{{-10, 70}, {-4, 4}, {-4, 4}},
        wrist{{-70, 20}, {-5, 5}, {-5, 5}}, hip{{-45, 35}, {-8, 8}, {-8, 12}},
        knee{{-70, 10}, {-4, 4}, {-4, 4}}, ankle{{-10, 70}, {-5, 5}, {-5, 5}};
    const std::pair<int, Limits> left[] = {{10, shoulder}, {11, elbow}, {12, wrist},
                                           {18, hip},      {19, knee},  {20, ankle}};
    for (const auto& [j, l] : left) {
      m[j] = l;
      m[j + 4] = Mirror(l);
    }
  }
  return m;
}

// A twist about joint j's parent bone, as the only rotation a leaf may have.
Eigen::Matrix3d LeafTwist(const KinematicTree& tree, int j, double degrees) {
  const Joints d = RestDirections(tree);
  return Eigen::AngleAxisd(degrees * M_PI / 180.0, d.row(j).transpose()).toRotationMatrix();
}

double Sin(double t) { return std::sin(2 * M_PI * t); }
double Pos(double v) { return std::max(0.0, v); }

// Euler angles (x, y, z) in degrees per joint; the right side is mirrored from the left.
struct Angles {
  std::map<int, Eigen::Vector3d> by_joint;
  void Set(int j, double x, double y, double z) { by_joint[j] = Eigen::Vector3d(x, y, z); }
  // Left joint j and its mirror j + offset, with separate left/right flexion.
  void Pair(int j, int offset, Eigen::Vector3d left, Eigen::Vector3d right_unmirrored) {
    by_joint[j] = left;
    by_joint[j + offset] = Eigen::Vector3d(right_unmirrored.x(), -right_unmirrored.y(),
                                           -right_unmirrored.z());
  }
};

Angles HumanoidClip(const std::string& clip, double t) {
  Angles a;
  const double s = Sin(t), c = std::cos(2 * M_PI * t);
  if (clip == "walk" || clip == "run") {
    const bool run = clip == "run";
    const double hip = run ? 45 : 25, arm = run ? 35 : 20;
    a.Pair(1, 1, {-hip * s, 0, 3}, {hip * s, 0, 3});
    a.Pair(4, 1, {(run ? 20 : 5) + (run ? 80 : 35) * Pos(-s), 0, 0},
           {(run ? 20 : 5) + (run ? 80 : 35) * Pos(s), 0, 0});
    a.Pair(7, 1, {10 * s, 0, 0}, {-10 * s, 0, 0});
    a.Pair(16, 1, {0, arm * s, run ? -60 : -75}, {0, -arm * s, run ? -60 : -75});
    a.Pair(18, 1, {0, run ? -90 : -15, 0}, {0, run ? -90 : -15, 0});
    a.Set(3, run ? 12 : 3, 5 * s, 0);
    a.Set(0, run ? 8 : 0, 0, 3 * s);
  } else if (clip == "jump") {
    const double crouch = 0.5 * (1 + c);  // 1 crouched at t = 0, 0 in the air at t = 0.5
    a.Pair(1, 1, {-70 * crouch + 10 * (1 - crouch), 0, 5}, {-70 * crouch + 10 * (1 - crouch), 0, 5});
    a.Pair(4, 1, {100 * crouch, 0, 0}, {100 * crouch, 0, 0});
    a.Pair(7, 1, {30 * crouch - 20 * (1 - crouch), 0, 0}, {30 * crouch - 20 * (1 - crouch), 0, 0});
    a.Set(3, 20 * crouch, 0, 0);
    a.Set(6, 10 * crouch, 0, 0);
    a.Pair(16, 1, {0, -30 * crouch, -50 * crouch + 60 * (1 - crouch)},
           {0, -30 * crouch, -50 * crouch + 60 * (1 - crouch)});
  } else if (clip == "squat") {
    const double depth = 0.5 * (1 - c);
    a.Pair(1, 1, {-110 * depth, 0, 10 * depth}, {-110 * depth, 0, 10 * depth});
    a.Pair(4, 1, {130 * depth, 0, 0}, {130 * depth, 0, 0});
    a.Pair(7, 1, {35 * depth, 0, 0}, {35 * depth, 0, 0});
    a.Set(3, 25 * depth, 0, 0);
    a.Pair(16, 1, {0, -80 * depth, -20}, {0, -80 * depth, -20});
  } else if (clip == "wave") {
    a.Pair(16, 1, {0, 0, -75}, {90, 0, -5});
    a.Pair(18, 1, {0, -10, 0}, {0, -(70 + 25 * Sin(2 * t)), 0});
    a.Set(12, 0, -10, 5);
    a.Set(3, 0, -8 * s, 0);
  } else if (clip == "sit") {
    a.Pair(1, 1, {-90, 0, 8}, {-90, 0, 8});
    a.Pair(4, 1, {90, 0, 0}, {90, 0, 0});
    a.Pair(16, 1, {0, -30, -70}, {0, -30, -70});
    a.Pair(18, 1, {0, -60, 0}, {0, -60, 0});
    a.Set(12, 0, 30 * s, 0);
    a.Set(6, 5, 8 * s, 0);
  } else if (clip == "lie_down") {
    a.Set(0, -90, 0, 0);
    a.Pair(1, 1, {-10 + 10 * s, 0, 5}, {-10 - 10 * s, 0, 5});
    a.Pair(4, 1, {10 + 20 * Pos(s), 0, 0}, {10 + 20 * Pos(-s), 0, 0});
    a.Pair(16, 1, {0, 0, -70 + 40 * t}, {0, 0, -70 + 40 * t});
    a.Set(12, -10, 20 * s, 0);
  }
  return a;
}

Angles QuadrupedClip(const std::string& clip, double t) {
  Angles a;
  auto leg = [&](int top, double phase, double amp, bool front) {
    const double s = Sin(t + phase);
    // Front legs: shoulder swings, elbow and wrist fold on the way forward.
    if (front) {
      a.Set(top, amp * s, 0, 0);
      a.Set(top + 1, 0.8 * amp * Pos(-s), 0, 0);
      a.Set(top + 2, -1.2 * amp * Pos(-s), 0, 0);
    } else {
      a.Set(top, amp * s, 0, 0);
      a.Set(top + 1, -0.9 * amp * Pos(-s), 0, 0);
      a.Set(top + 2, 0.9 * amp * Pos(-s), 0, 0);
    }
  };
  if (clip == "walk" || clip == "trot") {
    const double amp = clip == "walk" ? 22 : 35;
    const double lateral = clip == "walk" ? 0.25 : 0.5;  // walk: four-beat, trot: diagonal
    leg(10, 0.0, amp, true);
    leg(14, 0.5, amp, true);
    leg(18, 0.5 + lateral, amp, false);
    leg(22, lateral, amp, false);
    a.Set(7, 10, 15 * Sin(t), 0);
    a.Set(4, 5 * Sin(2 * t), 0, 0);
  } else if (clip == "gallop") {
    leg(10, 0.0, 45, true);
    leg(14, 0.08, 45, true);
    leg(18, 0.5, 45, false);
    leg(22, 0.58, 45, false);
    a.Set(1, 8 * Sin(t), 0, 0);
    a.Set(2, 8 * Sin(t), 0, 0);
    a.Set(7, -20, 0, 0);
  } else if (clip == "sit") {
    a.Set(0, -30, 0, 0);
    for (int j : {10, 14}) a.Set(j, 30, 0, 0);
    for (int j : {18, 22}) {
      a.Set(j, -45, 0, 0);
      a.Set(j + 1, -60, 0, 0);
      a.Set(j + 2, 70, 0, 0);
    }
    a.Set(4, -10 + 15 * Sin(t), 20 * Sin(t), 0);
    a.Set(7, 30, 20 * Sin(t), 0);
  } else if (clip == "lie_down") {
    for (int j : {10, 14}) {
      a.Set(j, -35, 0, 0);
      a.Set(j + 1, 60, 0, 0);
      a.Set(j + 2, -60, 0, 0);
    }
    for (int j : {18, 22}) {
      a.Set(j, -40, 0, 0);
      a.Set(j + 1, -70, 0, 0);
      a.Set(j + 2, 65, 0, 0);
    }
    a.Set(4, -20, 25 * Sin(t), 0);
    a.Set(7, -10, 30 * Sin(t), 0);
  } else if (clip == "jump") {
    const double stretch = 0.5 * (1 - std::cos(2 * M_PI * t));
    for (int j : {10, 14}) a.Set(j, -45 * stretch, 0, 0);
    for (int j : {18, 22}) a.Set(j, 40 * stretch, 0, 0);
    a.Set(0, -15 * stretch, 0, 0);
    a.Set(7, 25 * stretch, 0, 0);
  }
  return a;
}

}  // namespace

Eigen::Matrix3d EulerZYX(double x, double y, double z) {
  const double k = M_PI / 180.0;
  return (Eigen::AngleAxisd(z * k, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(y * k, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(x * k, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Pose RestPose(const KinematicTree& tree) {
  return {"rest", std::vector<Eigen::Matrix3d>(tree.num_joints(), Eigen::Matrix3d::Identity())};
}

Pose SamplePose(const KinematicTree& tree, std::mt19937_64& rng) {
  Pose pose = RestPose(tree);
  pose.name = "random";
  const std::map<int, Limits> limits = JointLimits(tree);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  // Joints move with probability 0.8 and otherwise stay near rest, so poses mix
  // strong and subtle articulation.
  auto draw = [&](const Range& r) {
    const double v = r.lo + (r.hi - r.lo) * u(rng);
    return v;
  };
  for (const auto& [j, l] : limits) {
    const double scale = (j == 0 || u(rng) < 0.8) ? 1.0 : 0.15;
    pose.local[j] = EulerZYX(scale * draw(l.x), j == 0 ? draw(l.y) : scale * draw(l.y),
                             scale * draw(l.z));
  }
  for (int j = 0; j < tree.num_joints(); ++j) {
    if (tree.is_leaf(j)) pose.local[j] = LeafTwist(tree, j, 30.0 * (2 * u(rng) - 1));
  }
  return pose;
}

std::vector<std::string> ClipNames(const KinematicTree& tree) {
  if (IsHumanoid(tree)) return {"walk", "run", "jump", "squat", "wave", "sit", "lie_down"};
  return {"walk", "trot", "gallop", "sit", "lie_down", "jump"};
}

Pose ClipPose(const KinematicTree& tree, const std::string& clip, int frame, int num_frames,
              double phase_offset, double amplitude, double yaw_degrees) {
  const double t = (frame + phase_offset) / num_frames;
  const Angles angles = IsHumanoid(tree) ? HumanoidClip(clip, t) : QuadrupedClip(clip, t);
  Pose pose = RestPose(tree);
  pose.name = absl::StrFormat("%s#%02d", clip, frame);
  for (const auto& [j, e] : angles.by_joint) {
    pose.local[j] = EulerZYX(amplitude * e.x(), amplitude * e.y(), amplitude * e.z());
  }
  pose.local[0] = EulerZYX(0, yaw_degrees, 0) * pose.local[0];
  return pose;
}

}  // namespace posetransfer::pipeline::synth
