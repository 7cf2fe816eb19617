// Joint placement from skinning weights: where two limb bones meet, a mesh passes from the
// parent bone's weights to the child's, and the middle of that band is the joint between
// them. The keypoint detector reads the far joints of the limbs worst (knees, ankles,
// feet, elbows, wrists, hands); the skinning network's weights say where they bend.
#ifndef POSETRANSFER_PIPELINE_MODEL_JOINT_PLACEMENT_H_
#define POSETRANSFER_PIPELINE_MODEL_JOINT_PLACEMENT_H_

#include <cstdint>
#include <vector>

#include <ATen/core/Tensor.h>

#include "pipeline/model/pose_transfer_net.h"
#include "pipeline/skeleton/kinematic_tree.h"

namespace posetransfer::pipeline {

/// The most rounds a runner may be set to (each one runs the skinning network once more).
inline constexpr int kMaxJointPlacementRounds = 8;
/// Share of the band's centroid in a placed joint each round; the rest is where the joint
/// was.
inline constexpr double kJointPlacementBlend = 0.5;

/// The joints of `tree` placed from weights: each limb's joints below its first one
/// (humanoid-24: knees, ankles, feet, elbows, wrists, hands; quadruped-26: elbows,
/// wrists, front paws, knees, ankles, back paws). Empty for any other tree.
std::vector<int64_t> WeightPlacedJoints(const KinematicTree& tree);

/// Row j (j > 0) of the result (B, K, 3) is the mean of points (B, N, 3) weighted by
/// w_j * w_parent(j) of weights (B, N, K) (rows summing to 1): the middle of the band
/// where the mesh passes from the parent's bone to j's. Row 0 (the root) is the points'
/// mean weighted by w_0. A row whose band is empty (all products under 1e-12) is the
/// points' mean. Same frame and units as `points`.
at::Tensor WeightBoundaryCentroids(const KinematicTree& tree, const at::Tensor& points,
                                   const at::Tensor& weights);

/// `rounds` rounds of: skin the PooledSubset of `analysis` (net.Skin), then move the
/// keypoints' WeightPlacedJoints kJointPlacementBlend of the way to those weights'
/// WeightBoundaryCentroids. Only analysis.keypoints change (none with rounds = 0 or a tree
/// without such joints); a source's weights come after, from the placed keypoints. Works
/// on a target's analysis too (PooledSubset encodes what Skin reads). The canonical frame.
void PlaceJointsFromWeights(PoseTransferNetImpl& net, MeshAnalysis& analysis, int rounds);

/// What follows detection in a runner: PlaceJointsFromWeights with the net's
/// joint_placement_rounds(), then, where `dense` (B, D, 3: the mesh's dense surface samples,
/// canonical frame) is defined and the net has a crop refiner, its keypoint_crop_rounds()
/// rounds (CropRefinedKeypoints, read in the frame of analysis.facing). Only
/// analysis.keypoints change.
void PlaceAndRefineKeypoints(PoseTransferNetImpl& net, MeshAnalysis& analysis,
                             const at::Tensor& dense);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_MODEL_JOINT_PLACEMENT_H_
