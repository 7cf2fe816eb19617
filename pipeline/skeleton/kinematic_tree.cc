#include "pipeline/skeleton/kinematic_tree.h"

#include <algorithm>
#include <set>
#include <utility>

#include "absl/strings/str_cat.h"

namespace posetransfer::pipeline {

absl::StatusOr<KinematicTree> KinematicTree::Create(std::string name,
                                                    std::vector<std::string> joint_names,
                                                    std::vector<int> parents,
                                                    std::vector<int> primary_child) {
  const int k = static_cast<int>(joint_names.size());
  if (k == 0) return absl::InvalidArgumentError("a kinematic tree needs at least one joint");
  if (static_cast<int>(parents.size()) != k || static_cast<int>(primary_child.size()) != k) {
    return absl::InvalidArgumentError(absl::StrCat(
        "kinematic tree '", name, "': ", k, " names but ", parents.size(), " parents and ",
        primary_child.size(), " primary children"));
  }
  std::set<std::string> seen;
  for (int j = 0; j < k; ++j) {
    if (joint_names[j].empty() || !seen.insert(joint_names[j]).second) {
      return absl::InvalidArgumentError(absl::StrCat(
          "kinematic tree '", name, "': joint ", j, " has an empty or repeated name '",
          joint_names[j], "'"));
    }
  }
  if (parents[0] != kNone) {
    return absl::InvalidArgumentError(
        absl::StrCat("kinematic tree '", name, "': joint 0 must be the root"));
  }
  KinematicTree tree;
  tree.children_.assign(k, {});
  std::vector<int> depth(k, 0);
  for (int j = 1; j < k; ++j) {
    if (parents[j] < 0 || parents[j] >= j) {
      return absl::InvalidArgumentError(absl::StrCat(
          "kinematic tree '", name, "': joint '", joint_names[j], "' has parent ",
          parents[j], "; parents must come before their children"));
    }
    tree.children_[parents[j]].push_back(j);
    depth[j] = depth[parents[j]] + 1;
  }
  for (int j = 0; j < k; ++j) {
    const std::vector<int>& kids = tree.children_[j];
    if (kids.empty() != (primary_child[j] == kNone) ||
        (!kids.empty() &&
         std::find(kids.begin(), kids.end(), primary_child[j]) == kids.end())) {
      return absl::InvalidArgumentError(absl::StrCat(
          "kinematic tree '", name, "': joint '", joint_names[j], "' has primary child ",
          primary_child[j], "; it must be one of its children, or none for a leaf"));
    }
  }
  tree.levels_.assign(*std::max_element(depth.begin(), depth.end()) + 1, {});
  for (int j = 0; j < k; ++j) tree.levels_[depth[j]].push_back(j);
  tree.name_ = std::move(name);
  tree.joint_names_ = std::move(joint_names);
  tree.parents_ = std::move(parents);
  tree.primary_child_ = std::move(primary_child);
  return tree;
}

absl::StatusOr<int> KinematicTree::JointIndex(absl::string_view joint_name) const {
  for (int j = 0; j < num_joints(); ++j) {
    if (joint_names_[j] == joint_name) return j;
  }
  return absl::NotFoundError(
      absl::StrCat("tree '", name_, "' has no joint called '", joint_name, "'"));
}

}  // namespace posetransfer::pipeline
