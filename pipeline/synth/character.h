// Procedural characters: a rest skeleton with sampled proportions, a smooth body surface
// around it (with clothing-like loose parts and disjoint accessories on some
// identities), meshed at a training and a test resolution, with ground-truth skinning
// weights. Deterministic for a seed.
#ifndef POSETRANSFER_PIPELINE_SYNTH_CHARACTER_H_
#define POSETRANSFER_PIPELINE_SYNTH_CHARACTER_H_

#include <cstdint>
#include <string>
#include <vector>

#include "pipeline/codec/vertex_attribute.h"
#include "pipeline/geometry/mesh.h"
#include "pipeline/skeleton/kinematic_tree.h"
#include "pipeline/synth/rest_skeleton.h"

namespace posetransfer::pipeline::synth {

/// One rest-pose meshing of a character with its skinning weights.
struct RestMesh {
  Mesh mesh;
  /// #V by K, rows sum to 1; column k belongs to joint k's bone (k -> primary child).
  AttributeValues weights;
};

struct Character {
  std::string id;
  const KinematicTree* tree = nullptr;
  Joints rest_joints;              // K by 3, metres, feet (or paws) on y = 0
  RestMesh train;                  // 1k-3k vertices
  RestMesh test;                   // 5k-12k vertices
  std::vector<std::string> traits; // e.g. "skirt", "hat": what this identity wears
  double height = 0.0;             // rest bounding-box height, metres
};

/// Builds the character of `tree` ("humanoid-24" or "quadruped-26") for `seed`.
Character BuildCharacter(const KinematicTree& tree, const std::string& id, uint64_t seed);

}  // namespace posetransfer::pipeline::synth

#endif  // POSETRANSFER_PIPELINE_SYNTH_CHARACTER_H_
