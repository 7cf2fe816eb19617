#include "pipeline/kinematics/twist_references.h"

#include <vector>

#include <ATen/ATen.h>

#include "absl/strings/match.h"
#include "pipeline/kinematics/rotation.h"

namespace posetransfer::pipeline {

at::Tensor TwistReferences(const KinematicTree& tree) {
  const int k = tree.num_joints();
  std::vector<int64_t> references(2 * k, -1);
  bool any = false;
  for (int j = 0; j < k; ++j) {
    const int c = tree.primary_child()[j];
    // The root's rotation is the Kabsch fit of all its bones.
    if (tree.parents()[j] == KinematicTree::kNone || c == KinematicTree::kNone) continue;
    std::vector<int> sides;
    for (int child : tree.children()[j]) {
      if (child != c) sides.push_back(child);
    }
    const std::string& name = tree.joint_names()[c];
    if (!tree.is_leaf(c) && (absl::EndsWith(name, "_knee") || absl::EndsWith(name, "_elbow"))) {
      references[2 * j] = c;
      references[2 * j + 1] = tree.primary_child()[c];
    } else if (sides.size() == 2) {
      references[2 * j] = sides[1];
      references[2 * j + 1] = sides[0];
    } else {
      continue;
    }
    any = true;
  }
  if (!any) return at::Tensor();
  return at::tensor(references, at::kLong).view({k, 2});
}

at::Tensor ReferenceTwist(const at::Tensor& bone, const at::Tensor& source_ref,
                          const at::Tensor& target_ref, const at::Tensor& has_reference,
                          const at::Tensor& given) {
  const at::Tensor axis = SafeNormalize(bone);
  const auto across = [&](const at::Tensor& v) { return v - (v * axis).sum(-1, true) * axis; };
  const at::Tensor ps = across(source_ref), pt = across(target_ref);
  // The sine of each reference's angle to the bone; the weaker of the two decides.
  const at::Tensor sine = at::minimum(SafeNorm(ps) / SafeNorm(source_ref).clamp_min(1e-12),
                                      SafeNorm(pt) / SafeNorm(target_ref).clamp_min(1e-12));
  const at::Tensor weight =
      ((sine - kTwistReferenceMinSine) / (kTwistReferenceFullSine - kTwistReferenceMinSine))
          .clamp(0.0, 1.0) *
      has_reference.to(sine.scalar_type()).view({1, -1});
  const at::Tensor reference =
      SafeNormalize(at::stack({(ps * pt).sum(-1), (axis * at::cross(ps, pt, -1)).sum(-1)}, -1));
  const at::Tensor base = given.defined()
                              ? SafeNormalize(given)
                              : at::stack({at::ones_like(sine), at::zeros_like(sine)}, -1);
  const at::Tensor w = weight.unsqueeze(-1);
  return w * reference + (1.0 - w) * base;
}

}  // namespace posetransfer::pipeline
