// A kinematic tree: named joints, each with a parent and (unless a leaf) a primary child
// whose bone j -> c(j) the inverse kinematics aligns (DESIGN.md §2 item 2).
//
// Joints are stored parents-first (parent(j) < j), joint 0 is the root and the only joint
// without a parent. The root's frame is the one spanned by the bones from the root to
// all of its children; the IK fits it with a Kabsch alignment.
#ifndef POSETRANSFER_PIPELINE_SKELETON_KINEMATIC_TREE_H_
#define POSETRANSFER_PIPELINE_SKELETON_KINEMATIC_TREE_H_

#include <string>
#include "absl/strings/string_view.h"
#include <vector>

#include "absl/status/statusor.h"

namespace posetransfer::pipeline {

/// A leaf joint has no child bone; where a bone segment is needed for it (skinning
/// weights, bone distances) it continues its parent's bone by this fraction of that bone.
inline constexpr double kLeafBoneExtension = 0.6;

class KinematicTree {
 public:
  /// Value for "no joint" in parent and primary-child tables.
  static constexpr int kNone = -1;

  /// Checks and builds a tree. `parents[0]` must be kNone and every other parent must
  /// come earlier; `primary_child[j]` must be kNone or one of j's children, and kNone
  /// exactly for the leaves. Names must be unique and non-empty. InvalidArgument on any
  /// violation, naming the joint.
  static absl::StatusOr<KinematicTree> Create(std::string name,
                                              std::vector<std::string> joint_names,
                                              std::vector<int> parents,
                                              std::vector<int> primary_child);

  const std::string& name() const { return name_; }
  int num_joints() const { return static_cast<int>(joint_names_.size()); }
  const std::vector<std::string>& joint_names() const { return joint_names_; }
  const std::vector<int>& parents() const { return parents_; }
  const std::vector<int>& primary_child() const { return primary_child_; }
  /// children()[j]: every child of j in increasing index order.
  const std::vector<std::vector<int>>& children() const { return children_; }
  /// levels()[d]: the joints at depth d (levels()[0] == {0}), increasing index order.
  /// Joints of one level depend only on earlier levels, so the IK batches over them.
  const std::vector<std::vector<int>>& levels() const { return levels_; }
  bool is_leaf(int j) const { return primary_child_[j] == kNone; }

  /// Index of the joint called `joint_name`, or NotFound.
  absl::StatusOr<int> JointIndex(absl::string_view joint_name) const;

 private:
  KinematicTree() = default;

  std::string name_;
  std::vector<std::string> joint_names_;
  std::vector<int> parents_;
  std::vector<int> primary_child_;
  std::vector<std::vector<int>> children_;
  std::vector<std::vector<int>> levels_;
};

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_SKELETON_KINEMATIC_TREE_H_
