#include "pipeline/data/zero_ad_biped.h"

#include "absl/strings/str_cat.h"

namespace posetransfer::pipeline {
namespace {

constexpr int kHip = 0, kNeck = 15, kThighLeft = 30, kThighRight = 33, kFootLeft = 32,
              kFootRight = 35;
// The torso's bones, from the root up (hip, spine, spine1, chest).
constexpr int kTorsoBones[] = {kHip, 1, 2, 3};

// The bone whose origin is each humanoid-24 joint (pelvis and toes are placed apart).
constexpr int kJointBone[24] = {
    kHip,        // 0 pelvis
    kThighLeft,  // 1 left_hip
    kThighRight, // 2 right_hip
    kHip,        // 3 spine1 (on the way to the neck; bone set in Make)
    31,          // 4 left_knee <- leg_L
    34,          // 5 right_knee <- leg_R
    kHip,        // 6 spine2 (likewise)
    kFootLeft,   // 7 left_ankle <- foot_L
    kFootRight,  // 8 right_ankle <- foot_R
    kHip,        // 9 spine3 (likewise)
    kFootLeft,   // 10 left_foot (toes, in foot_L)
    kFootRight,  // 11 right_foot (toes, in foot_R)
    15,          // 12 neck
    4,           // 13 left_collar <- shoulder_L
    19,          // 14 right_collar <- shoulder_R
    16,          // 15 head
    5,           // 16 left_shoulder <- arm_L
    20,          // 17 right_shoulder <- arm_R
    6,           // 18 left_elbow <- forearm_L
    21,          // 19 right_elbow <- forearm_R
    7,           // 20 left_wrist <- hand_L
    22,          // 21 right_wrist <- hand_R
    8,           // 22 left_hand <- finger_L
    23,          // 23 right_hand <- finger_R
};

// x in bone `bone`'s frame, for a point at `x` (model frame) in the bind pose.
Eigen::Vector3f InBone(const ZeroAdModel& body, int bone, const Eigen::Vector3f& x) {
  const BoneState& b = body.bind_states[bone];
  return b.rotation.conjugate() * (x - b.translation);
}

}  // namespace

absl::StatusOr<ZeroAdBipedKeypoints> ZeroAdBipedKeypoints::Make(const ZeroAdModel& body) {
  if (body.bind_states.size() != kZeroAdBipedBones) {
    return absl::InvalidArgumentError(absl::StrCat("a 0 A.D. biped has ", kZeroAdBipedBones,
                                                   " bones, this body ",
                                                   body.bind_states.size()));
  }
  ZeroAdBipedKeypoints keypoints;
  for (int j = 0; j < 24; ++j) keypoints.anchors_.push_back({kJointBone[j], Eigen::Vector3f::Zero()});

  const Eigen::Vector3f left = body.bind_states[kThighLeft].translation;
  const Eigen::Vector3f right = body.bind_states[kThighRight].translation;
  const Eigen::Vector3f pelvis =
      0.5f * (left + right) + Eigen::Vector3f(0, 0.88f * 0.5f * (left - right).norm(), 0);
  keypoints.anchors_[0].local = InBone(body, kHip, pelvis);
  const Eigen::Vector3f neck = body.bind_states[kNeck].translation;
  for (const auto& [joint, share] : {std::pair{3, 0.30f}, std::pair{6, 0.63f}, std::pair{9, 0.75f}}) {
    const Eigen::Vector3f x = pelvis + share * (neck - pelvis);
    int bone = kHip;
    for (int b : kTorsoBones) {
      if (body.bind_states[b].translation.y() <= x.y()) bone = b;
    }
    keypoints.anchors_[joint] = {bone, InBone(body, bone, x)};
  }

  for (const auto& [joint, foot] : {std::pair{10, kFootLeft}, std::pair{11, kFootRight}}) {
    const Eigen::Vector3f ankle = body.bind_states[foot].translation;
    int front = -1;
    for (size_t v = 0; v < body.bones.size(); ++v) {
      int most = 0;
      for (int k = 1; k < 4; ++k) {
        if (body.weights[v][k] > body.weights[v][most]) most = k;
      }
      if (body.bones[v][most] != foot) continue;
      if (front < 0 || body.mesh.V(v, 2) < body.mesh.V(front, 2)) front = static_cast<int>(v);
    }
    if (front < 0) {
      return absl::InvalidArgumentError(absl::StrCat("no vertex is skinned to foot bone ", foot));
    }
    const Eigen::Vector3f tip = body.mesh.V.row(front).transpose();
    keypoints.anchors_[joint].local = InBone(body, foot, ankle + 0.6f * (tip - ankle));
  }
  return keypoints;
}

absl::StatusOr<Keypoints> ZeroAdBipedKeypoints::Posed(const std::vector<BoneState>& pose,
                                                      double scale) const {
  if (pose.size() != kZeroAdBipedBones) {
    return absl::InvalidArgumentError(absl::StrCat("a pose of ", pose.size(),
                                                   " bones for a 0 A.D. biped"));
  }
  Keypoints K(24, 3);
  for (int j = 0; j < 24; ++j) {
    const Anchor& a = anchors_[j];
    K.row(j) = (pose[a.bone].Apply(a.local).cast<double>() * scale).transpose();
  }
  MirrorZeroAdToRightHanded(&K);
  return K;
}

}  // namespace posetransfer::pipeline
