// The two kinematic trees the product ships.
//
// humanoid-24: the 24 SMPL joints in SMPL order and with SMPL's names (index: name <-
// parent): 0 pelvis (root), 1 left_hip <- 0, 2 right_hip <- 0, 3 spine1 <- 0,
// 4 left_knee <- 1, 5 right_knee <- 2, 6 spine2 <- 3, 7 left_ankle <- 4,
// 8 right_ankle <- 5, 9 spine3 <- 6, 10 left_foot <- 7, 11 right_foot <- 8, 12 neck <- 9,
// 13 left_collar <- 9, 14 right_collar <- 9, 15 head <- 12, 16 left_shoulder <- 13,
// 17 right_shoulder <- 14, 18 left_elbow <- 16, 19 right_elbow <- 17,
// 20 left_wrist <- 18, 21 right_wrist <- 19, 22 left_hand <- 20, 23 right_hand <- 21.
// Primary children follow the limb (pelvis -> spine1, spine3 -> neck, hips -> knees, ...);
// leaves are the feet, the head and the hands. Root frame: pelvis -> both hips and
// pelvis -> spine1.
//
// quadruped-26 (in the spirit of SMAL, with one chain per leg): 0 pelvis (root),
// 1 spine1 <- 0, 2 spine2 <- 1, 3 chest <- 2, 4 neck <- 3, 5 head <- 4, 6 muzzle <- 5,
// 7 tail1 <- 0, 8 tail2 <- 7, 9 tail3 <- 8 (tail tip),
// 10 front_left_shoulder <- 3, 11 front_left_elbow <- 10, 12 front_left_wrist <- 11,
// 13 front_left_paw <- 12, 14 front_right_shoulder <- 3, 15 front_right_elbow <- 14,
// 16 front_right_wrist <- 15, 17 front_right_paw <- 16, 18 back_left_hip <- 0,
// 19 back_left_knee <- 18, 20 back_left_ankle <- 19, 21 back_left_paw <- 20,
// 22 back_right_hip <- 0, 23 back_right_knee <- 22, 24 back_right_ankle <- 23,
// 25 back_right_paw <- 24. Primary children: pelvis -> spine1, chest -> neck, the
// rest follow their chain; leaves are the muzzle, the tail tip and the four paws. The
// body runs along +Z (head forward), +Y up. Root frame: pelvis -> spine1, tail1 and both
// back hips.
#ifndef POSETRANSFER_PIPELINE_SKELETON_STANDARD_TREES_H_
#define POSETRANSFER_PIPELINE_SKELETON_STANDARD_TREES_H_

#include "absl/strings/string_view.h"

#include "absl/status/statusor.h"
#include "pipeline/skeleton/kinematic_tree.h"

namespace posetransfer::pipeline {

/// The SMPL-ordered 24-joint humanoid tree, named "humanoid-24".
const KinematicTree& Humanoid24Tree();

/// The 26-joint quadruped tree, named "quadruped-26".
const KinematicTree& Quadruped26Tree();

/// True for humanoid-24, the tree whose characters walk on two legs.
bool IsHumanoid(const KinematicTree& tree);

/// One of the trees above by name; NotFound for any other name.
absl::StatusOr<const KinematicTree*> StandardTree(absl::string_view name);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_SKELETON_STANDARD_TREES_H_
