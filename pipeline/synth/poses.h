// Poses of procedural characters: a random sampler with per-joint limits and named motion
// clips. A pose is one local rotation per joint (DESIGN.md §2 item 2: L_j in the parent's
// rotated frame). In the rest pose every frame is the world frame (+X left, +Y up, +Z
// forward), so limits are stated about those axes.
//
// Leaf joints (feet, head, hands, muzzle, tail tip, paws) only twist about their
// parent's bone: no keypoint below them could show any other rotation.
#ifndef POSETRANSFER_PIPELINE_SYNTH_POSES_H_
#define POSETRANSFER_PIPELINE_SYNTH_POSES_H_

#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "pipeline/skeleton/kinematic_tree.h"
#include "pipeline/synth/rest_skeleton.h"

namespace posetransfer::pipeline::synth {

struct Pose {
  std::string name;                   // "random#17", "walk#04", "rest"
  std::vector<Eigen::Matrix3d> local; // K local rotations
};

/// The rest pose (every rotation the identity).
Pose RestPose(const KinematicTree& tree);

/// A random pose within the joint limits of `tree`: knees and elbows bend one way, the
/// spine moderately, shoulders and hips in cones, the root's yaw free.
Pose SamplePose(const KinematicTree& tree, std::mt19937_64& rng);

/// Names of the motion clips of `tree`'s species: humanoids walk, run, jump, squat, wave,
/// sit and lie_down; quadrupeds walk, trot, gallop, sit, lie_down and jump.
std::vector<std::string> ClipNames(const KinematicTree& tree);

/// Frame `frame` of `num_frames` of clip `clip`, at phase (frame + phase_offset) /
/// num_frames and with the clip's amplitudes scaled by `amplitude`; the root's yaw is
/// `yaw_degrees`. Unknown clip names give the rest pose.
Pose ClipPose(const KinematicTree& tree, const std::string& clip, int frame, int num_frames,
              double phase_offset, double amplitude, double yaw_degrees);

/// Rz(z) Ry(y) Rx(x), angles in degrees.
Eigen::Matrix3d EulerZYX(double x_degrees, double y_degrees, double z_degrees);

}  // namespace posetransfer::pipeline::synth

#endif  // POSETRANSFER_PIPELINE_SYNTH_POSES_H_
