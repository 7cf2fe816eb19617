#include "pipeline/kinematics/tree_levels.h"

#include <ATen/ATen.h>

#include "pipeline/kinematics/rotation.h"

namespace posetransfer::pipeline {
namespace {

at::Tensor LongTensor(const std::vector<int64_t>& values) {
  return at::tensor(values, at::TensorOptions().dtype(at::kLong));
}

}  // namespace

std::vector<TreeLevel> TreeLevels(const KinematicTree& tree) {
  std::vector<TreeLevel> levels;
  for (size_t d = 1; d < tree.levels().size(); ++d) {
    TreeLevel level;
    std::vector<int64_t> index, parent, start, end;
    std::vector<uint8_t> leaf;
    for (int j : tree.levels()[d]) {
      const int p = tree.parents()[j];
      level.joints.push_back(j);
      level.parents.push_back(p);
      index.push_back(j);
      parent.push_back(p);
      const bool is_leaf = tree.is_leaf(j);
      start.push_back(is_leaf ? p : j);
      end.push_back(is_leaf ? j : tree.primary_child()[j]);
      leaf.push_back(is_leaf ? 1 : 0);
    }
    level.joint_index = LongTensor(index);
    level.parent_index = LongTensor(parent);
    level.bone_start = LongTensor(start);
    level.bone_end = LongTensor(end);
    level.is_leaf = at::tensor(at::ArrayRef<uint8_t>(leaf)).to(at::kBool);
    levels.push_back(std::move(level));
  }
  return levels;
}

at::Tensor StackJoints(const std::vector<at::Tensor>& per_joint,
                       const std::vector<int>& joints) {
  std::vector<at::Tensor> picked;
  picked.reserve(joints.size());
  for (int j : joints) picked.push_back(per_joint[j]);
  return at::stack(picked, 1);
}

at::Tensor RootFrameVectors(const KinematicTree& tree, const at::Tensor& joints) {
  const std::vector<int>& kids = tree.children()[0];
  TORCH_CHECK(kids.size() >= 2, "tree '", tree.name(),
              "' needs at least two children of the root to fix the root frame");
  const at::Tensor root = joints.select(1, 0);
  std::vector<at::Tensor> vectors;
  for (int c : kids) vectors.push_back(joints.select(1, c) - root);
  for (size_t i = 0; i + 1 < kids.size(); ++i) {
    const at::Tensor scale = 0.5 * (SafeNorm(vectors[i]) + SafeNorm(vectors[i + 1]));
    vectors.push_back(SafeNormalize(at::cross(vectors[i], vectors[i + 1], -1)) *
                      scale.unsqueeze(-1));
  }
  return at::stack(vectors, 1);
}

}  // namespace posetransfer::pipeline
