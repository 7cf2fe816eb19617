// The humanoid-24 keypoints of a 0 A.D. biped: a body skinned to the standard skeleton
// of 0ad-data's art/skeletons/biped.xml (46 bones, in that file's order: 0 hip, 1 spine,
// 2 spine1, 3 chest, 4-9 the left shoulder, arm, forearm, hand, finger and fingertip,
// 15 neck, 16 head, 19-24 the right arm's six, 30-32 the left thigh, leg and foot, 33-35
// the right's, the others props and helpers). Each keypoint is a point fixed in one bone:
// the joint at that bone's origin, as the generator places it (pipeline/synth), except
//   - pelvis: above the middle of the two thighs' origins by 0.88 of half their distance
//     (the generator's hip offset, 0.75 right and 0.66 down), fixed in the hip bone;
//   - spine1, spine2, spine3: 0.30, 0.63 and 0.75 of the way from the pelvis to the neck,
//     as the generator spaces them (0 A.D.'s spine bones start below the thighs), each
//     fixed in the highest of the hip, spine, spine1 and chest bones that starts below
//     it in the bind pose;
//   - left_foot / right_foot (the toes): 0.6 of the way from the ankle to the
//     foremost bind-pose vertex (-Z in the file's left-handed frame) skinned mostly to
//     the foot bone.
#ifndef POSETRANSFER_PIPELINE_DATA_ZERO_AD_BIPED_H_
#define POSETRANSFER_PIPELINE_DATA_ZERO_AD_BIPED_H_

#include <vector>

#include "absl/status/statusor.h"
#include "pipeline/codec/zero_ad_model.h"
#include "pipeline/data/mesh_record.h"

namespace posetransfer::pipeline {

inline constexpr int kZeroAdBipedBones = 46;

class ZeroAdBipedKeypoints {
 public:
  /// InvalidArgument when `body` does not have kZeroAdBipedBones bones, or no vertex is
  /// skinned mostly to a foot bone.
  static absl::StatusOr<ZeroAdBipedKeypoints> Make(const ZeroAdModel& body);

  /// The 24 keypoints (humanoid-24 order, model frame times `scale`, mirrored into the
  /// pipeline's frame as ZeroAdCharacter::Posed mirrors the meshes) with the bones in
  /// `pose` (kZeroAdBipedBones states, model frame). InvalidArgument for another size.
  absl::StatusOr<Keypoints> Posed(const std::vector<BoneState>& pose, double scale) const;

 private:
  struct Anchor {
    int bone = 0;
    Eigen::Vector3f local;  // in the bone's frame
  };
  std::vector<Anchor> anchors_;  // 24
};

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_DATA_ZERO_AD_BIPED_H_
