// Posing a rest mesh with the kinematics core: FK from local rotations, per-bone
// transforms, linear blend skinning. The generator and the oracle share this code path,
// which is what makes the oracle exact.
#ifndef POSETRANSFER_PIPELINE_SYNTH_POSE_MESH_H_
#define POSETRANSFER_PIPELINE_SYNTH_POSE_MESH_H_

#include "pipeline/codec/vertex_attribute.h"
#include "pipeline/geometry/mesh.h"
#include "pipeline/skeleton/kinematic_tree.h"
#include "pipeline/synth/poses.h"
#include "pipeline/synth/rest_skeleton.h"

namespace posetransfer::pipeline::synth {

struct PosedMesh {
  Vertices V;     // #V by 3, metres, same vertex order as the rest mesh
  Joints joints;  // K by 3 posed keypoints
};

/// Poses the rest mesh `V` (#V by 3) with skinning weights `W` (#V by K) and rest
/// joints (K by 3) by `pose`. Computed in double precision.
PosedMesh PoseRestMesh(const KinematicTree& tree, const Joints& rest_joints, const Vertices& V,
                       const AttributeValues& W, const Pose& pose);

}  // namespace posetransfer::pipeline::synth

#endif  // POSETRANSFER_PIPELINE_SYNTH_POSE_MESH_H_
