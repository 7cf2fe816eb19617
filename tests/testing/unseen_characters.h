// Generated characters that no data set holds, in sampled poses: what tests of a shipped
// model read as bodies it has never seen.
#ifndef POSETRANSFER_TESTS_TESTING_UNSEEN_CHARACTERS_H_
#define POSETRANSFER_TESTS_TESTING_UNSEEN_CHARACTERS_H_

#include <cstdint>
#include <vector>

#include "pipeline/codec/vertex_attribute.h"
#include "pipeline/geometry/mesh.h"
#include "pipeline/skeleton/kinematic_tree.h"
#include "pipeline/synth/rest_skeleton.h"
#include "pipeline/train/training_set.h"

namespace posetransfer::testing {

struct UnseenMesh {
  pipeline::Mesh mesh;      // the character's train-resolution mesh, posed (metres, +Y up)
  pipeline::synth::Joints joints;  // K by 3, the rig's posed joints
  pipeline::AttributeValues weights;  // #V by K, the rig's skinning weights
};

/// `identities` characters of `tree` (ids "unseen0", ..., seeds first_seed, first_seed +
/// 1, ...), each in `poses` poses drawn by SamplePose from one generator seeded with
/// `pose_seed`; identity by identity.
std::vector<UnseenMesh> UnseenPosedMeshes(const pipeline::KinematicTree& tree, int identities,
                                          int poses, uint64_t first_seed, uint64_t pose_seed);

/// The same meshes as a training set of `tree`: an identity per character (ids "unseen0",
/// ...), its poses with their faces, the rig's joints as the keypoint labels.
pipeline::TrainingSet UnseenTrainingSet(const pipeline::KinematicTree& tree, int identities,
                                        int poses, uint64_t first_seed, uint64_t pose_seed);

}  // namespace posetransfer::testing

#endif  // POSETRANSFER_TESTS_TESTING_UNSEEN_CHARACTERS_H_
