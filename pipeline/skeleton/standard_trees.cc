#include "pipeline/skeleton/standard_trees.h"

#include <cstdlib>
#include <iostream>

#include "absl/strings/str_cat.h"

namespace posetransfer::pipeline {
namespace {

constexpr int kNone = KinematicTree::kNone;

// The tables are constants of the program: a failure is a programming error.
const KinematicTree& Checked(absl::StatusOr<KinematicTree> tree) {
  if (!tree.ok()) {
    std::cerr << "invalid built-in kinematic tree: " << tree.status() << "\n";
    std::abort();
  }
  return *new KinematicTree(*std::move(tree));
}

}  // namespace

const KinematicTree& Humanoid24Tree() {
  static const KinematicTree& tree = Checked(KinematicTree::Create(
      "humanoid-24",
      {"pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2",
       "left_ankle", "right_ankle", "spine3", "left_foot", "right_foot", "neck",
       "left_collar", "right_collar", "head", "left_shoulder", "right_shoulder",
       "left_elbow", "right_elbow", "left_wrist", "right_wrist", "left_hand", "right_hand"},
      {kNone, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21},
      {3, 4, 5, 6, 7, 8, 9, 10, 11, 12, kNone, kNone, 15, 16, 17, kNone, 18, 19, 20, 21, 22,
       23, kNone, kNone}));
  return tree;
}

const KinematicTree& Quadruped26Tree() {
  static const KinematicTree& tree = Checked(KinematicTree::Create(
      "quadruped-26",
      {"pelvis", "spine1", "spine2", "chest", "neck", "head", "muzzle", "tail1", "tail2",
       "tail3", "front_left_shoulder", "front_left_elbow", "front_left_wrist",
       "front_left_paw", "front_right_shoulder", "front_right_elbow", "front_right_wrist",
       "front_right_paw", "back_left_hip", "back_left_knee", "back_left_ankle",
       "back_left_paw", "back_right_hip", "back_right_knee", "back_right_ankle",
       "back_right_paw"},
      {kNone, 0, 1, 2, 3, 4, 5, 0, 7, 8, 3, 10, 11, 12, 3, 14, 15, 16, 0, 18, 19, 20, 0, 22,
       23, 24},
      {1, 2, 3, 4, 5, 6, kNone, 8, 9, kNone, 11, 12, 13, kNone, 15, 16, 17, kNone, 19, 20,
       21, kNone, 23, 24, 25, kNone}));
  return tree;
}

bool IsHumanoid(const KinematicTree& tree) { return tree.name() == Humanoid24Tree().name(); }

absl::StatusOr<const KinematicTree*> StandardTree(absl::string_view name) {
  if (name == Humanoid24Tree().name()) return &Humanoid24Tree();
  if (name == Quadruped26Tree().name()) return &Quadruped26Tree();
  return absl::NotFoundError(absl::StrCat("unknown kinematic tree '", name,
                                          "'; known trees: humanoid-24, quadruped-26"));
}

}  // namespace posetransfer::pipeline
