#include "tests/testing/unseen_characters.h"

#include <random>

#include "absl/strings/str_cat.h"
#include "pipeline/synth/character.h"
#include "pipeline/synth/pose_mesh.h"
#include "pipeline/synth/poses.h"

namespace posetransfer::testing {

std::vector<UnseenMesh> UnseenPosedMeshes(const pipeline::KinematicTree& tree, int identities,
                                          int poses, uint64_t first_seed, uint64_t pose_seed) {
  std::vector<UnseenMesh> meshes;
  std::mt19937_64 rng(pose_seed);
  for (int identity = 0; identity < identities; ++identity) {
    const pipeline::synth::Character c = pipeline::synth::BuildCharacter(
        tree, absl::StrCat("unseen", identity), first_seed + identity);
    for (int p = 0; p < poses; ++p) {
      const pipeline::synth::PosedMesh posed =
          pipeline::synth::PoseRestMesh(tree, c.rest_joints, c.train.mesh.V, c.train.weights,
                                        pipeline::synth::SamplePose(tree, rng));
      meshes.push_back({pipeline::Mesh{posed.V, c.train.mesh.F}, posed.joints, c.train.weights});
    }
  }
  return meshes;
}

pipeline::TrainingSet UnseenTrainingSet(const pipeline::KinematicTree& tree, int identities,
                                        int poses, uint64_t first_seed, uint64_t pose_seed) {
  pipeline::TrainingSet set;
  set.tree = tree.name();
  const std::vector<UnseenMesh> meshes =
      UnseenPosedMeshes(tree, identities, poses, first_seed, pose_seed);
  for (size_t i = 0; i < meshes.size(); ++i) {
    if (i % poses == 0) {
      set.identities.emplace_back();
      set.identities.back().id = absl::StrCat("unseen", i / poses);
      set.identities.back().faces = meshes[i].mesh.F;
    }
    set.identities.back().poses.push_back(meshes[i].mesh.V);
    set.identities.back().keypoints.push_back(meshes[i].joints);
  }
  return set;
}

}  // namespace posetransfer::testing
