#include "pipeline/train/training_set.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numeric>

#include <ATen/ATen.h>
#include <Eigen/Geometry>

#include "absl/container/flat_hash_set.h"
#include "absl/strings/str_cat.h"
#include "pipeline/codec/mesh_file.h"
#include "pipeline/common/status_macros.h"
#include "pipeline/geometry/canonical_frame.h"
#include "pipeline/geometry/surface_samples.h"
#include "pipeline/geometry/vertex_normals.h"
#include "pipeline/kinematics/tensor_convert.h"
#include "pipeline/model/pose_transfer_net.h"
#include "pipeline/skeleton/standard_trees.h"

namespace posetransfer::pipeline {
namespace {

namespace fs = std::filesystem;

at::Tensor ToTensor(const Eigen::MatrixXf& m) { return MatrixToTensor(m).to(at::kFloat); }

// `count` distinct entries of `candidates` (with replacement when there are fewer).
std::vector<int> RandomSubset(std::vector<int> candidates, int count, std::mt19937_64& rng) {
  std::vector<int> subset(static_cast<size_t>(count));
  if (candidates.size() >= static_cast<size_t>(count)) {
    std::shuffle(candidates.begin(), candidates.end(), rng);
    std::copy(candidates.begin(), candidates.begin() + count, subset.begin());
  } else {
    std::uniform_int_distribution<int> pick(0, static_cast<int>(candidates.size()) - 1);
    for (int& s : subset) s = candidates[static_cast<size_t>(pick(rng))];
  }
  return subset;
}

std::vector<int> Iota(int64_t n) {
  std::vector<int> all(static_cast<size_t>(n));
  std::iota(all.begin(), all.end(), 0);
  return all;
}

// The tree called `tree_name` (one of StandardTree's; null for any other name) and its
// "neck" and "head" joints; head is -1 when either is missing.
struct HeadOfTree {
  const KinematicTree* tree = nullptr;
  int neck = -1, head = -1;
};
HeadOfTree FindHead(const std::string& tree_name) {
  const absl::StatusOr<const KinematicTree*> tree = StandardTree(tree_name);
  if (!tree.ok()) return {};
  const absl::StatusOr<int> neck = (*tree)->JointIndex("neck"), head = (*tree)->JointIndex("head");
  if (!neck.ok() || !head.ok()) return {*tree};
  return {*tree, *neck, *head};
}

// Indices of the `points` (#P by 3) outside the head of the body with joints
// `keypoints` (K by 3, same frame and units) of `tree` (see AugmentOptions::head_cut):
// a point is in the head when its nearest bone (parent -> joint segment) ends at the
// head joint or a joint below it, and it lies past the plane across neck -> head at
// `fraction` of that bone's length.
std::vector<int> OutsideHead(const Vertices& points, const Keypoints& keypoints,
                             const HeadOfTree& tree, double fraction) {
  const std::vector<int>& parents = tree.tree->parents();
  const int k = tree.tree->num_joints();
  std::vector<bool> in_head(static_cast<size_t>(k), false);
  for (int j = 0; j < k; ++j) {
    in_head[j] = j == tree.head || (parents[j] >= 0 && in_head[parents[j]]);
  }
  const Eigen::RowVector3d base = keypoints.row(tree.neck);
  const Eigen::RowVector3d axis = keypoints.row(tree.head) - base;
  const double length_sq = std::max(axis.squaredNorm(), 1e-12);
  std::vector<int> kept;
  for (int64_t i = 0; i < points.rows(); ++i) {
    const Eigen::RowVector3d p = points.row(i).cast<double>();
    if ((p - base).dot(axis) <= fraction * length_sq) {
      kept.push_back(static_cast<int>(i));
      continue;
    }
    double best = std::numeric_limits<double>::infinity();
    bool nearest_in_head = false;
    for (int j = 1; j < k; ++j) {
      const Eigen::RowVector3d a = keypoints.row(parents[j]), ab = keypoints.row(j) - a;
      const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-12), 0.0, 1.0);
      const double d = (p - a - t * ab).squaredNorm();
      if (d < best) {
        best = d;
        nearest_in_head = in_head[j];
      }
    }
    if (!nearest_in_head) kept.push_back(static_cast<int>(i));
  }
  return kept;
}

// The entries of `candidates` (indices into `points`, #P by 3) at or below `fraction` of
// the points' height along +Y (see AugmentOptions::lower_crop).
std::vector<int> BelowHeight(const Vertices& points, std::vector<int> candidates, double fraction) {
  if (points.rows() == 0) return candidates;
  const float low = points.col(1).minCoeff(), high = points.col(1).maxCoeff();
  const float cut = low + static_cast<float>(fraction) * (high - low);
  candidates.erase(std::remove_if(candidates.begin(), candidates.end(),
                                  [&](int i) { return points(i, 1) > cut; }),
                   candidates.end());
  return candidates;
}

// An identity index for one side of a quadruple, never `other` (an index, or
// set.identities.size() for none): uniform over all identities, or, with extra_share >= 0
// and both groups non-empty, from the extra roots' group with probability extra_share and
// from the first root's otherwise (AugmentOptions::extra_share). A group holding only
// `other` gives way to the whole set.
size_t DrawIdentity(const TrainingSet& set, double extra_share, size_t other,
                    std::uniform_real_distribution<double>& u, std::mt19937_64& rng) {
  const size_t all = set.identities.size();
  size_t begin = 0, end = all;
  if (extra_share >= 0 && set.extra_begin > 0 && set.extra_begin < all) {
    if (u(rng) < extra_share) {
      begin = set.extra_begin;
    } else {
      end = set.extra_begin;
    }
    if (end - begin == 1 && other == begin) {
      begin = 0;
      end = all;
    }
  }
  const bool skip = other >= begin && other < end;
  const size_t n = end - begin - (skip ? 1 : 0);
  size_t i = begin + static_cast<size_t>(u(rng) * n) % n;
  if (skip && i >= other) ++i;
  return i;
}

// The turn by `angle` (radians) about the horizontal axis across the facing of
// `keypoints` (K by 3, +Y up) of `tree`: a positive angle leans the front down.
Eigen::Matrix3f PitchAboutSide(const KinematicTree& tree, const Vertices& keypoints, float angle) {
  // FacingFromJoints: the facing is R_y(yaw) (0, 0, 1) = (sin, 0, cos); R_y(yaw) (1, 0, 0) =
  // (cos, 0, -sin) is across it, and a turn about it by a positive angle takes +Y to the front.
  const at::Tensor cs = FacingFromJoints(tree, ToTensor(keypoints).unsqueeze(0)).squeeze(0);
  const float c = cs[0].item<float>(), s = cs[1].item<float>();
  return Eigen::AngleAxisf(angle, Eigen::Vector3f(c, 0, -s)).toRotationMatrix();
}

}  // namespace

absl::StatusOr<TrainingSet> TrainingSet::Load(const std::string& root,
                                              const std::string& species,
                                              const std::vector<std::string>& extra_roots) {
  TrainingSet set;
  std::vector<std::string> roots = {root};
  roots.insert(roots.end(), extra_roots.begin(), extra_roots.end());
  absl::flat_hash_set<std::string> ids;
  for (const std::string& r : roots) {
    const fs::path train = fs::path(r) / "train";
    if (!fs::is_directory(train)) {
      return absl::NotFoundError(absl::StrCat("no training meshes under ", train.string()));
    }
    std::vector<fs::path> dirs;
    for (const auto& entry : fs::directory_iterator(train)) {
      if (entry.is_directory()) dirs.push_back(entry.path());
    }
    std::sort(dirs.begin(), dirs.end());
    for (const fs::path& dir : dirs) {
      std::vector<std::string> bases;
      for (const auto& entry : fs::directory_iterator(dir)) {
        if (entry.path().extension() == ".drc") {
          bases.push_back((entry.path().parent_path() / entry.path().stem()).string());
        }
      }
      std::sort(bases.begin(), bases.end());
      TrainingIdentity identity;
      for (const std::string& base : bases) {
        PT_ASSIGN_OR_RETURN(MeshLabels labels, ReadMeshLabels(base));
        if (labels.species != species) break;
        if (!set.tree.empty() && labels.tree != set.tree) {
          return absl::InvalidArgumentError(absl::StrCat(base, " is a ", labels.tree,
                                                         " mesh; the others are ", set.tree));
        }
        PT_ASSIGN_OR_RETURN(AttributedMesh mesh, ReadMeshFile(base + ".drc"));
        if (!identity.poses.empty() && mesh.mesh.num_vertices() != identity.poses[0].rows()) {
          return absl::DataLossError(absl::StrCat(base, ": vertex count differs within identity"));
        }
        identity.id = labels.identity;
        set.tree = labels.tree;
        if (identity.poses.empty()) identity.faces = mesh.mesh.F;
        identity.poses.push_back(std::move(mesh.mesh.V));
        identity.keypoints.push_back(std::move(labels.keypoints));
      }
      if (identity.poses.size() < 2) continue;
      if (!ids.insert(identity.id).second) {
        return absl::InvalidArgumentError(
            absl::StrCat("identity ", identity.id, " is in two training roots (", dir.string(), ")"));
      }
      set.identities.push_back(std::move(identity));
    }
    if (&r == &roots.front()) set.extra_begin = set.identities.size();
  }
  if (set.identities.size() < 2) {
    return absl::FailedPreconditionError(absl::StrCat(
        "need at least two ", species, " training identities with two poses each in ", root));
  }
  return set;
}

TrainingBatch SampleBatch(const TrainingSet& set, int batch, int points,
                          const AugmentOptions& augment, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<float> gauss(0.0f, 1.0f);
  const int k = static_cast<int>(set.identities[0].keypoints[0].rows());
  const HeadOfTree head = FindHead(set.tree);
  std::vector<at::Tensor> pts[4], kps[4], world[4], center[4], scale[4], dense_points[4],
      normals[4];
  std::vector<float> facing_noise[4];
  for (int b = 0; b < batch; ++b) {
    const size_t i1 = DrawIdentity(set, augment.extra_share, set.identities.size(), u, rng);
    const size_t i2 = DrawIdentity(set, augment.extra_share, i1, u, rng);
    for (int side = 0; side < 2; ++side) {
      const TrainingIdentity& id = set.identities[side == 0 ? i1 : i2];
      const size_t n_pose = id.poses.size();
      const size_t p0 = static_cast<size_t>(u(rng) * n_pose) % n_pose;
      size_t p1 = static_cast<size_t>(u(rng) * (n_pose - 1)) % (n_pose - 1);
      if (p1 >= p0) ++p1;
      const bool headless = augment.head_cut > 0 && head.head >= 0 && u(rng) < augment.head_cut;
      const double cut = headless ? 0.5 * u(rng) : 0.0;
      const bool cropped = augment.lower_crop > 0 && u(rng) < augment.lower_crop;
      const double crop_at = cropped ? 0.4 + 0.5 * u(rng) : 1.0;
      // The points of the pose-p0 positions `at_p0` that this identity is read with.
      auto kept_points = [&](const Vertices& at_p0) {
        std::vector<int> kept =
            headless ? OutsideHead(at_p0, id.keypoints[p0], head, cut) : Iota(at_p0.rows());
        return cropped ? BelowHeight(at_p0, std::move(kept), crop_at) : kept;
      };
      // `count` points spread over the part of the body this identity is read with.
      auto surface_of_body = [&](int64_t count) {
        // A part of the body from more points: a head is far less than half of it, the
        // lowest 0.4 of its height more than a fifth.
        const int64_t drawn = cropped ? 5 * count : headless ? 2 * count : count;
        std::vector<SurfacePoint> surface = SampleSurface(id.poses[p0], id.faces, drawn, rng());
        if ((headless || cropped) && !surface.empty()) {
          std::vector<int> body = kept_points(SurfacePositions(id.poses[p0], id.faces, surface));
          if (body.size() < static_cast<size_t>(count)) body = Iota(surface.size());  // keep it all
          // Evenly spaced in SampleSurface's order (strata by height): over the whole part.
          std::vector<SurfacePoint> spread(static_cast<size_t>(count));
          for (size_t i = 0; i < spread.size(); ++i) {
            spread[i] = surface[static_cast<size_t>(body[i * body.size() / spread.size()])];
          }
          surface = std::move(spread);
        }
        return surface;
      };
      // One set of surface points or one vertex subset per identity.
      std::vector<SurfacePoint> surface;
      if (u(rng) < augment.surface_fraction) surface = surface_of_body(points);
      std::vector<int> subset;
      if (surface.empty()) {
        std::vector<int> candidates = kept_points(id.poses[p0]);
        if (candidates.empty()) candidates = Iota(id.poses[0].rows());
        subset = RandomSubset(std::move(candidates), points, rng);
      }
      const std::vector<SurfacePoint> dense =
          augment.dense_samples > 0 ? surface_of_body(augment.dense_samples)
                                    : std::vector<SurfacePoint>();
      const Eigen::Vector3f aniso(1 + augment.max_anisotropy * (2 * u(rng) - 1),
                                  1 + augment.max_anisotropy * (2 * u(rng) - 1),
                                  1 + augment.max_anisotropy * (2 * u(rng) - 1));
      for (int pose = 0; pose < 2; ++pose) {
        const int role = side * 2 + pose;
        const size_t p = pose == 0 ? p0 : p1;
        const float yaw = augment.random_yaw ? static_cast<float>(2 * M_PI * u(rng)) : 0.0f;
        Eigen::Matrix3f tilt = Eigen::Matrix3f::Identity();
        if (augment.max_tilt_degrees > 0) {
          const float axis = static_cast<float>(2 * M_PI * u(rng));
          const float angle = static_cast<float>(augment.max_tilt_degrees * M_PI / 180 * u(rng));
          tilt = Eigen::AngleAxisf(angle, Eigen::Vector3f(std::cos(axis), 0, std::sin(axis)))
                     .toRotationMatrix();
        }
        Eigen::Matrix3f R =
            tilt * Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitY()).toRotationMatrix() *
            aniso.asDiagonal();
        if (augment.pitch_share > 0 && head.tree != nullptr && u(rng) < augment.pitch_share) {
          const float angle =
              static_cast<float>(augment.max_pitch_degrees * M_PI / 180 * (2 * u(rng) - 1));
          R = PitchAboutSide(*head.tree, id.keypoints[p].cast<float>() * R.transpose(), angle) * R;
        }
        Vertices V(points, 3);
        if (surface.empty()) {
          for (int i = 0; i < points; ++i) V.row(i) = id.poses[p].row(subset[i]);
        } else {
          V = SurfacePositions(id.poses[p], id.faces, surface);
        }
        V = V * R.transpose();
        if (augment.normals) {
          // The normals of the mesh as turned and stretched, so they stay its surface's.
          const Vertices N = OutwardVertexNormals(id.poses[p] * R.transpose(), id.faces);
          Vertices n(points, 3);
          if (surface.empty()) {
            for (int i = 0; i < points; ++i) n.row(i) = N.row(subset[i]);
          } else {
            n = SurfacePositions(N, id.faces, surface);
            for (int i = 0; i < points; ++i) {
              const float length = n.row(i).norm();
              if (length > 0) n.row(i) /= length;
            }
          }
          normals[role].push_back(ToTensor(n));
        }
        const Vertices K = id.keypoints[p].cast<float>() * R.transpose();
        // Loaded meshes passed Validate(), so their frame always fits.
        const CanonicalFrame frame = *FitCanonicalFrame(V, UpAxis::kPlusY);
        const float s = static_cast<float>(frame.scale);
        Vertices noisy = V;
        for (int i = 0; i < noisy.size(); ++i) noisy.data()[i] += augment.noise * s * gauss(rng);
        world[role].push_back(ToTensor(V));
        pts[role].push_back(ToTensor(ToCanonical(noisy, frame)));
        kps[role].push_back(ToTensor(ToCanonical(K, frame)));
        if (augment.dense_samples > 0) {
          // A mesh without a triangle of positive area has its vertices.
          const Vertices D =
              dense.empty() ? id.poses[p] : SurfacePositions(id.poses[p], id.faces, dense);
          dense_points[role].push_back(ToTensor(ToCanonical(D * R.transpose(), frame)));
        }
        center[role].push_back(ToTensor(frame.center.transpose().cast<float>()).view({1, 3}));
        scale[role].push_back(at::full({1, 1}, s));
        facing_noise[role].push_back(gauss(rng));
      }
    }
  }
  TrainingBatch out;
  for (int r = 0; r < 4; ++r) {
    out.points[r] = at::stack(pts[r]);
    out.keypoints[r] = at::stack(kps[r]).view({batch, k, 3});
    out.world[r] = at::stack(world[r]);
    out.center[r] = at::stack(center[r]);
    out.scale[r] = at::stack(scale[r]);
    out.facing_noise[r] = at::tensor(facing_noise[r]);
    if (augment.dense_samples > 0) out.dense[r] = at::stack(dense_points[r]);
    if (augment.normals) out.normals[r] = at::stack(normals[r]);
  }
  return out;
}

TrainingBatch SliceBatch(const TrainingBatch& batch, int64_t begin, int64_t count) {
  TrainingBatch out;
  for (int r = 0; r < 4; ++r) {
    for (auto [from, to] : {std::pair{&batch.points[r], &out.points[r]},
                            {&batch.keypoints[r], &out.keypoints[r]},
                            {&batch.world[r], &out.world[r]},
                            {&batch.center[r], &out.center[r]},
                            {&batch.scale[r], &out.scale[r]},
                            {&batch.facing_noise[r], &out.facing_noise[r]},
                            {&batch.dense[r], &out.dense[r]},
                            {&batch.normals[r], &out.normals[r]}}) {
      if (from->defined()) *to = from->narrow(0, begin, count);
    }
  }
  return out;
}

}  // namespace posetransfer::pipeline
