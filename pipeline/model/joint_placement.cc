#include "pipeline/model/joint_placement.h"

#include <string>

#include <ATen/ATen.h>

namespace posetransfer::pipeline {

std::vector<int64_t> WeightPlacedJoints(const KinematicTree& tree) {
  std::vector<std::string> names;
  if (tree.name() == "humanoid-24") {
    for (const char* side : {"left_", "right_"}) {
      for (const char* joint : {"knee", "ankle", "foot", "elbow", "wrist", "hand"}) {
        names.push_back(std::string(side) + joint);
      }
    }
  } else if (tree.name() == "quadruped-26") {
    for (const char* leg : {"front_left_", "front_right_"}) {
      for (const char* joint : {"elbow", "wrist", "paw"}) names.push_back(std::string(leg) + joint);
    }
    for (const char* leg : {"back_left_", "back_right_"}) {
      for (const char* joint : {"knee", "ankle", "paw"}) names.push_back(std::string(leg) + joint);
    }
  }
  std::vector<int64_t> joints;
  for (const std::string& name : names) {
    // Both trees are built in standard_trees.cc with these names.
    joints.push_back(tree.JointIndex(name).value());
  }
  return joints;
}

at::Tensor WeightBoundaryCentroids(const KinematicTree& tree, const at::Tensor& points,
                                   const at::Tensor& weights) {
  std::vector<int64_t> parent(static_cast<size_t>(tree.num_joints()));
  for (int j = 1; j < tree.num_joints(); ++j) parent[j] = tree.parents()[static_cast<size_t>(j)];
  parent[0] = 0;  // the root's own column: w_0 * w_0, replaced below by w_0
  at::Tensor band = weights * weights.index_select(2, at::tensor(parent, at::kLong));  // (B, N, K)
  band.select(2, 0).copy_(weights.select(2, 0));
  const at::Tensor mass = band.sum(1).unsqueeze(-1);                                  // (B, K, 1)
  const at::Tensor centroid = at::matmul(band.transpose(1, 2), points) / mass.clamp_min(1e-12);
  return at::where(mass > 1e-12, centroid, points.mean(1, /*keepdim=*/true).expand_as(centroid));
}

void PlaceJointsFromWeights(PoseTransferNetImpl& net, MeshAnalysis& analysis, int rounds) {
  if (rounds <= 0) return;
  const std::vector<int64_t> placed = WeightPlacedJoints(net.tree());
  if (placed.empty()) return;
  const at::Tensor index = at::tensor(placed, at::kLong);
  MeshAnalysis subset = net.PooledSubset(analysis);
  for (int round = 0; round < rounds; ++round) {
    const at::Tensor target =
        WeightBoundaryCentroids(net.tree(), subset.points, net.Skin(subset)).index_select(1, index);
    const at::Tensor current = subset.keypoints.index_select(1, index);
    subset.keypoints = subset.keypoints.index_copy(
        1, index, current + kJointPlacementBlend * (target - current));
  }
  analysis.keypoints = subset.keypoints;
}

void PlaceAndRefineKeypoints(PoseTransferNetImpl& net, MeshAnalysis& analysis,
                             const at::Tensor& dense) {
  PlaceJointsFromWeights(net, analysis, net.joint_placement_rounds());
  if (!dense.defined() || !net.options().keypoint_crops) return;
  for (int round = 0; round < net.keypoint_crop_rounds(); ++round) {
    analysis.keypoints = net.CropRefinedKeypoints(dense, analysis.keypoints, analysis.facing);
  }
}

}  // namespace posetransfer::pipeline
