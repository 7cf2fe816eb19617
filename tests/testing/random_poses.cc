#include "tests/testing/random_poses.h"

#include <vector>

#include "pipeline/kinematics/forward_kinematics.h"
#include "pipeline/kinematics/rotation.h"

namespace posetransfer::testing {

using pipeline::KinematicTree;

at::Tensor RandomRotations(at::IntArrayRef batch_shape, at::ScalarType dtype,
                           at::Generator& gen) {
  // Normalised Gaussian quaternions are uniform on SO(3).
  std::vector<int64_t> shape(batch_shape.begin(), batch_shape.end());
  shape.push_back(4);
  const at::Tensor q = pipeline::SafeNormalize(at::randn(shape, gen, at::kDouble));
  const at::Tensor w = q.select(-1, 0), x = q.select(-1, 1), y = q.select(-1, 2),
                   z = q.select(-1, 3);
  const at::Tensor R = at::stack({1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
                                  2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                                  2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)},
                                 -1);
  return R.unflatten(-1, {3, 3}).to(dtype);
}

at::Tensor RandomSkeleton(const KinematicTree& tree, int64_t batch, at::ScalarType dtype,
                          at::Generator& gen) {
  const int64_t k = tree.num_joints();
  const at::Tensor directions =
      pipeline::SafeNormalize(at::randn({batch, k, 3}, gen, at::kDouble));
  const at::Tensor lengths = 0.1 + 0.3 * at::rand({batch, k, 1}, gen, at::kDouble);
  std::vector<at::Tensor> joints(k);
  joints[0] = at::randn({batch, 3}, gen, at::kDouble);
  for (int j = 1; j < k; ++j) {
    joints[j] = joints[tree.parents()[j]] + (directions * lengths).select(1, j);
  }
  return at::stack(joints, 1).to(dtype);
}

at::Tensor TwistAxes(const KinematicTree& tree, const at::Tensor& joints) {
  std::vector<at::Tensor> axes;
  axes.push_back(at::zeros_like(joints.select(1, 0)));
  for (int j = 1; j < tree.num_joints(); ++j) {
    axes.push_back(tree.is_leaf(j)
                       ? joints.select(1, j) - joints.select(1, tree.parents()[j])
                       : joints.select(1, tree.primary_child()[j]) - joints.select(1, j));
  }
  return at::stack(axes, 1);
}

RandomPose MakeRandomPose(const KinematicTree& tree, const at::Tensor& source,
                          at::Generator& gen) {
  const int64_t b = source.size(0), k = tree.num_joints();
  const at::ScalarType dtype = source.scalar_type();
  const at::Tensor axes = TwistAxes(tree, source);
  at::Tensor local = RandomRotations({b, k}, dtype, gen);
  // Leaves only twist: a swing there would move no joint and could not be recovered.
  const at::Tensor angle = (at::rand({b, k}, gen, at::kDouble) * 6.0 - 3.0).to(dtype);
  const at::Tensor leaf_twist =
      pipeline::TwistRotation(axes, at::stack({angle.cos(), angle.sin()}, -1));
  for (int j = 0; j < k; ++j) {
    if (tree.is_leaf(j)) local.select(1, j).copy_(leaf_twist.select(1, j));
  }
  RandomPose pose;
  pose.local = local;
  pose.target = pipeline::ForwardKinematics(tree, source, pipeline::GlobalRotations(tree, local));
  at::Tensor phi = pipeline::TwistAngle(local, axes);
  phi.select(1, 0).zero_();
  pose.twist = at::stack({phi.cos(), phi.sin()}, -1);
  return pose;
}

double MaxAbs(const at::Tensor& x) { return x.abs().max().item<double>(); }

double MaxAngleBetween(const at::Tensor& A, const at::Tensor& B) {
  const at::Tensor R = at::matmul(A.to(at::kDouble).transpose(-1, -2), B.to(at::kDouble));
  return pipeline::RotationAngle(R).max().item<double>();
}

}  // namespace posetransfer::testing
