// The bone-side check of skinning weights. A bone runs inside the body, so the surface
// around a vertex it moves faces away from it. The skinning network reads points, not
// the surface, and where a source is posed with one part against another (a leg tucked
// under the belly, an arm folded against the chest) it gives the vertices of one part to
// a bone of the other that only lies near them in that pose: that bone lies on the outer
// side of those vertices' surface. The check drops such weights.
#ifndef POSETRANSFER_PIPELINE_MODEL_BONE_SIDE_CHECK_H_
#define POSETRANSFER_PIPELINE_MODEL_BONE_SIDE_CHECK_H_

#include <ATen/core/Tensor.h>

#include "pipeline/skeleton/kinematic_tree.h"

namespace posetransfer::pipeline {

/// A weight is dropped where the direction from its bone's nearest point to the vertex
/// makes a cosine below -kBoneSideCosine with the vertex's outward normal and that point
/// lies over kBoneSideDistance (canonical units: the mesh's largest side is 1) beyond the
/// vertex's tangent plane: the distance keeps a bone the detector placed a little off a
/// thin limb's axis.
inline constexpr double kBoneSideCosine = 0.15;
inline constexpr double kBoneSideDistance = 0.02;
/// A vertex that would keep less than this share of its weight keeps its weights as they
/// were: the network gave it mostly to bones outside its surface, and what is left is too
/// little to be read (scaled up, it did far worse), or its surface winds inside out.
inline constexpr double kBoneSideMinKept = 0.2;
/// Half-widths of the ramps about those thresholds: a weight is dropped in full 0.05 past
/// its cosine's and 0.005 past its distance's, kept in full as far short of them, and in
/// part between; a vertex's checked weights replace its own in full from 0.05 over the
/// share it keeps. A small change in the mesh or the keypoints makes a small change.
inline constexpr double kBoneSideRamp = 0.05;
inline constexpr double kBoneSideDistanceRamp = 0.005;

/// Skinning weights (B, N, K; rows sum to 1) of `points` (B, N, 3) with unit outward
/// normals `normals` (B, N, 3; a zero row is never checked), the bones of `tree` given by
/// its joints `joints` (B, K, 3), all in one frame (canonical units): each row without
/// the weights on bones lying outside its vertex's surface (as above, in part within the
/// ramps), renormalised to sum to 1. (B, N, K).
at::Tensor CheckBoneSides(const KinematicTree& tree, const at::Tensor& points,
                          const at::Tensor& normals, const at::Tensor& joints,
                          const at::Tensor& weights);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_MODEL_BONE_SIDE_CHECK_H_
