// Rest skeletons of procedural characters.
//
// Every identity of one tree shares the same bone *directions* in the rest pose; only
// bone lengths (the proportions) differ. That makes "the source identity posed with the
// target's joint rotations" exactly what twist-swing IK reproduces from keypoints, so the
// oracle transfer is exact for rest-pose sources (DESIGN.md §4).
//
// Frame: metres, +Y up, facing +Z, the character's left on +X; the lowest rest vertex
// stands at y = 0.
#ifndef POSETRANSFER_PIPELINE_SYNTH_REST_SKELETON_H_
#define POSETRANSFER_PIPELINE_SYNTH_REST_SKELETON_H_

#include <random>
#include <vector>

#include <Eigen/Core>

#include "pipeline/skeleton/kinematic_tree.h"

namespace posetransfer::pipeline::synth {

/// K by 3 joint positions, row-major, double precision for generation.
using Joints = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

/// Unit direction of the rest offset parent(j) -> j for every joint j > 0 of `tree`
/// (row 0 is zero). K by 3. Supported trees: humanoid-24 and quadruped-26.
Joints RestDirections(const KinematicTree& tree);

/// Rest joints from per-joint offset lengths (metres, index j = offset parent(j) -> j;
/// entry 0 is the root's height above the floor).
Joints RestJoints(const KinematicTree& tree, const std::vector<double>& lengths);

/// Samples proportions for `tree`: humanoids 1.4-2.0 m tall with varied leg, torso and
/// arm ratios and shoulder/hip widths; quadrupeds from cat-sized to horse-sized with
/// varied leg, neck and tail lengths. Returns offset lengths for RestJoints.
std::vector<double> SampleLengths(const KinematicTree& tree, std::mt19937_64& rng);

}  // namespace posetransfer::pipeline::synth

#endif  // POSETRANSFER_PIPELINE_SYNTH_REST_SKELETON_H_
