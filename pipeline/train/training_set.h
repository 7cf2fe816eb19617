// The weakly supervised training data: posed meshes with keypoint labels and identity
// ids, nothing else (no rotations, no cross-identity truth), and the sampling of
// training quadruples (two poses of each of two identities).
#ifndef POSETRANSFER_PIPELINE_TRAIN_TRAINING_SET_H_
#define POSETRANSFER_PIPELINE_TRAIN_TRAINING_SET_H_

#include <random>
#include <string>
#include <vector>

#include <ATen/core/Tensor.h>

#include "absl/status/statusor.h"
#include "pipeline/data/mesh_record.h"
#include "pipeline/geometry/mesh.h"

namespace posetransfer::pipeline {

struct TrainingIdentity {
  std::string id;
  std::vector<Vertices> poses;     // each #V by 3, metres, one shared vertex order
  Faces faces;                     // #F by 3, shared by the poses
  std::vector<Keypoints> keypoints;  // K by 3 per pose
};

struct TrainingSet {
  std::string tree;  // e.g. "humanoid-24"
  std::vector<TrainingIdentity> identities;
  /// identities[extra_begin...] came from Load's extra roots (extra_begin == size(): none).
  size_t extra_begin = 0;

  /// Reads ROOT/train/<id>/NNNN.drc and the keypoints and identity of each sidecar, for
  /// the identities of `species` ("humanoid" or "quadruped"), from `root` and then from
  /// each of `extra_roots`. Needs two identities with two poses each at least;
  /// InvalidArgument when the roots' trees differ or two hold one identity id.
  static absl::StatusOr<TrainingSet> Load(const std::string& root, const std::string& species,
                                          const std::vector<std::string>& extra_roots = {});
};

struct AugmentOptions {
  double max_anisotropy = 0.1;  // per-axis scale in [1 - a, 1 + a], per identity
  double noise = 0.002;         // Gaussian input noise, fraction of the mesh extent
  bool random_yaw = true;       // rotate each mesh about +Y
  /// Share of identities whose points are spread evenly over the surface (SampleSurface,
  /// as a client's mesh is read) instead of a random subset of its vertices.
  double surface_fraction = 0.5;
  /// Each mesh is tilted about a random horizontal axis by an angle drawn from
  /// [0, max_tilt_degrees] (with its labels), so the networks also see bodies lying,
  /// swimming or crawling; 0 keeps every body upright (and draws nothing from the rng).
  double max_tilt_degrees = 0;
  /// Share of meshes pitched forwards or backwards about their own left-right axis (the
  /// horizontal axis across their labelled facing, FacingFromJoints) by an angle drawn
  /// from [-max_pitch_degrees, max_pitch_degrees], with their labels: bodies lying prone
  /// or on their back, swimming, crawling or bending over. Unlike max_tilt it never rolls
  /// a body onto its side, so a humanoid's facing label (across its hips) stays defined
  /// at any angle; a quadruped's (along its spine) only below 90 degrees less its spine's
  /// slope. Drawn after the turn about +Y; 0 draws nothing from the rng.
  double pitch_share = 0;
  double max_pitch_degrees = 90;
  /// Share of identities read without their head, as characters modelled or exported
  /// without one are: the points nearest to a bone ending at the tree's "head" joint or
  /// beyond it, and past a plane across the neck-to-head bone at a random place in its
  /// first half, are left out (the labels stay). Measured on one pose and kept for both
  /// of the identity's meshes. 0 (or a tree without "neck" and "head") draws nothing
  /// from the rng.
  double head_cut = 0;
  /// Share of identities read only below a random height, as a body cropped at the chest,
  /// the waist or the knees: the points above a horizontal plane at a random place in
  /// [0.4, 0.9] of the mesh's height (+Y) are left out (the labels stay), so the facing
  /// network also learns the cues of the legs and feet, not only the head's. Measured on
  /// one pose and kept for both of the identity's meshes; drawn after (and combined with)
  /// head_cut. 0 draws nothing from the rng.
  double lower_crop = 0;
  /// Share of identity draws (two per quadruple) taken from the extra roots' identities
  /// (TrainingSet::extra_begin onward) instead of the first root's, so a few real
  /// characters beside many generated ones are seen as often as wanted. Negative: every
  /// identity is equally likely, and no extra number is drawn from the rng. Ignored when
  /// either group is empty.
  double extra_share = -1;
  /// Dense surface samples of each mesh for the crop refiner (TrainingBatch::dense; the
  /// same part of the body the mesh is read with); 0 = none, and nothing more is drawn
  /// from the rng.
  int64_t dense_samples = 0;
  /// Unit outward normals of the points (TrainingBatch::normals), for the bone-side check
  /// of the weights in training; false draws nothing more from the rng either way.
  bool normals = false;
};

/// One batch of quadruples. Role r: 0 = A (identity 1, pose a: the source), 1 = B
/// (identity 1, pose b), 2 = C (identity 2, pose c: the target), 3 = D (identity 2,
/// pose d). Identity 1's two meshes share one random vertex subset or one set of surface
/// points, and so do identity 2's.
struct TrainingBatch {
  at::Tensor points[4];     // (B, P, 3) canonical network input (with noise)
  at::Tensor keypoints[4];  // (B, K, 3) canonical keypoint labels
  at::Tensor world[4];      // (B, P, 3) metres, without noise (loss targets)
  at::Tensor center[4];     // (B, 1, 3) canonical frame: world = canonical * scale + center
  at::Tensor scale[4];      // (B, 1, 1)
  at::Tensor facing_noise[4];  // (B,) standard normal draws for the facing jitter
  at::Tensor dense[4];  // (B, AugmentOptions::dense_samples, 3) canonical, without noise
                        // (undefined where dense_samples is 0)
  at::Tensor normals[4];  // (B, P, 3) unit outward normals of `points` (OutwardVertexNormals of
                          // the mesh as read, its vertices' or interpolated at its surface
                          // points; a zero row has none), in the canonical frame's axes
                          // (undefined unless AugmentOptions::normals)
};

TrainingBatch SampleBatch(const TrainingSet& set, int batch, int points,
                          const AugmentOptions& augment, std::mt19937_64& rng);

/// Rows [begin, begin + count) of every tensor of `batch` (one rank's share).
TrainingBatch SliceBatch(const TrainingBatch& batch, int64_t begin, int64_t count);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_TRAIN_TRAINING_SET_H_
