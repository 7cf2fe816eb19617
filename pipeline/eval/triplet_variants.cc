#include "pipeline/eval/triplet_variants.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>
#include <utility>

#include "absl/strings/str_cat.h"

namespace posetransfer::pipeline {
namespace {

using Character = std::pair<int64_t, int64_t>;  // vertex and face count

Character CharacterOf(const Mesh& mesh) { return {mesh.num_vertices(), mesh.num_faces()}; }

// The truth with its source's faces (the same vertex order), for merging or cutting as the
// source is.
Mesh TruthMesh(const Triplet& t) { return {t.truth.V, t.source.F}; }

std::vector<bool> Not(const std::vector<bool>& v) {
  std::vector<bool> out(v.size());
  for (size_t i = 0; i < v.size(); ++i) out[i] = !v[i];
  return out;
}

}  // namespace

absl::StatusOr<TripletVariant> ParseTripletVariant(absl::string_view text) {
  if (text.empty()) return TripletVariant::kAsIs;
  if (text == "lowpoly") return TripletVariant::kLowPoly;
  if (text == "headless") return TripletVariant::kHeadless;
  return absl::InvalidArgumentError(
      absl::StrCat("unknown triplet variant '", text, "'; known: lowpoly, headless"));
}

VertexClusters GridClusters(const Vertices& V, int cells) {
  VertexClusters out;
  out.label.resize(static_cast<size_t>(V.rows()));
  if (V.rows() == 0) return out;
  const Eigen::RowVector3f lo = V.colwise().minCoeff();
  cells = std::max(cells, 1);
  const float side = (V.colwise().maxCoeff() - lo).maxCoeff() / static_cast<float>(cells);
  std::map<std::array<int64_t, 3>, int> index;
  for (int64_t i = 0; i < V.rows(); ++i) {
    std::array<int64_t, 3> cell{};
    for (int a = 0; a < 3; ++a) {
      // The highest vertex along the longest side closes the last cell.
      cell[a] = side > 0 ? std::min<int64_t>(cells - 1, static_cast<int64_t>(std::floor((V(i, a) - lo(a)) / side)))
                         : 0;
    }
    out.label[static_cast<size_t>(i)] = index.emplace(cell, out.count).first->second;
    if (out.label[static_cast<size_t>(i)] == out.count) ++out.count;
  }
  return out;
}

Mesh MergeClusters(const Mesh& mesh, const VertexClusters& clusters) {
  Mesh out;
  out.V = Vertices::Zero(clusters.count, 3);
  std::vector<int> members(static_cast<size_t>(clusters.count), 0);
  for (int64_t i = 0; i < mesh.num_vertices(); ++i) {
    const int c = clusters.label[static_cast<size_t>(i)];
    out.V.row(c) += mesh.V.row(i);
    ++members[static_cast<size_t>(c)];
  }
  for (int c = 0; c < clusters.count; ++c) out.V.row(c) /= static_cast<float>(members[static_cast<size_t>(c)]);
  std::vector<Eigen::Matrix<int32_t, 1, 3>> faces;
  std::set<std::array<int32_t, 3>> seen;
  for (int64_t f = 0; f < mesh.num_faces(); ++f) {
    Eigen::Matrix<int32_t, 1, 3> face;
    for (int k = 0; k < 3; ++k) face(k) = clusters.label[static_cast<size_t>(mesh.F(f, k))];
    if (face(0) == face(1) || face(1) == face(2) || face(0) == face(2)) continue;
    std::array<int32_t, 3> key{face(0), face(1), face(2)};
    std::sort(key.begin(), key.end());
    if (seen.insert(key).second) faces.push_back(face);
  }
  out.F.resize(static_cast<int64_t>(faces.size()), 3);
  for (size_t f = 0; f < faces.size(); ++f) out.F.row(static_cast<int64_t>(f)) = faces[f];
  return out;
}

Mesh KeepVertices(const Mesh& mesh, const std::vector<bool>& keep) {
  std::vector<int32_t> index(keep.size(), -1);
  int32_t kept = 0;
  for (size_t i = 0; i < keep.size(); ++i) {
    if (keep[i]) index[i] = kept++;
  }
  Mesh out;
  out.V.resize(kept, 3);
  for (size_t i = 0; i < keep.size(); ++i) {
    if (keep[i]) out.V.row(index[i]) = mesh.V.row(static_cast<int64_t>(i));
  }
  std::vector<int64_t> faces;
  for (int64_t f = 0; f < mesh.num_faces(); ++f) {
    if (keep[mesh.F(f, 0)] && keep[mesh.F(f, 1)] && keep[mesh.F(f, 2)]) faces.push_back(f);
  }
  out.F.resize(static_cast<int64_t>(faces.size()), 3);
  for (size_t r = 0; r < faces.size(); ++r) {
    for (int k = 0; k < 3; ++k) out.F(static_cast<int64_t>(r), k) = index[mesh.F(faces[r], k)];
  }
  return out;
}

std::vector<bool> HeadVertices(const std::vector<const Vertices*>& poses, double fraction) {
  if (poses.empty()) return {};
  const int64_t n = poses[0]->rows();
  std::vector<int> votes(static_cast<size_t>(n), 0);
  for (const Vertices* V : poses) {
    const float lo = V->col(1).minCoeff(), hi = V->col(1).maxCoeff();
    const float cut = lo + static_cast<float>(fraction) * (hi - lo);
    for (int64_t i = 0; i < n; ++i) votes[static_cast<size_t>(i)] += (*V)(i, 1) > cut;
  }
  std::vector<bool> head(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) {
    head[static_cast<size_t>(i)] = 2 * votes[static_cast<size_t>(i)] > static_cast<int>(poses.size());
  }
  return head;
}

absl::Status ApplyTripletVariant(TripletVariant variant, std::vector<Triplet>& triplets) {
  for (const Triplet& t : triplets) {
    if (t.truth.num_vertices() != t.source.num_vertices()) {
      return absl::InvalidArgumentError(absl::StrCat("triplet ", t.id, ": the truth has ",
                                                     t.truth.num_vertices(), " vertices, its source ",
                                                     t.source.num_vertices()));
    }
  }
  if (variant == TripletVariant::kLowPoly) {
    for (Triplet& t : triplets) {
      const VertexClusters source = GridClusters(t.source.V, kLowPolyCells);
      t.truth = MergeClusters(TruthMesh(t), source);
      t.source = MergeClusters(t.source, source);
      t.target = MergeClusters(t.target, GridClusters(t.target.V, kLowPolyCells));
    }
  } else if (variant == TripletVariant::kHeadless) {
    std::map<Character, std::vector<const Vertices*>> poses;
    for (const Triplet& t : triplets) {
      for (const Mesh* m : {&t.source, &t.target}) poses[CharacterOf(*m)].push_back(&m->V);
    }
    std::map<Character, std::vector<bool>> bodies;  // true: kept (not the head)
    for (const Triplet& t : triplets) {
      for (const Mesh* m : {&t.source, &t.target}) {
        const std::vector<const Vertices*>& seen = poses[CharacterOf(*m)];
        if (seen.size() < 3) {
          return absl::InvalidArgumentError(absl::StrCat(
              "triplet ", t.id, ": a character with ", m->num_vertices(), " vertices appears in ",
              seen.size(), " meshes; finding its head needs 3 poses at least"));
        }
        if (!bodies.count(CharacterOf(*m))) bodies[CharacterOf(*m)] = Not(HeadVertices(seen));
      }
    }
    for (Triplet& t : triplets) {
      const std::vector<bool>& source = bodies[CharacterOf(t.source)];
      t.truth = KeepVertices(TruthMesh(t), source);
      t.target = KeepVertices(t.target, bodies[CharacterOf(t.target)]);
      t.source = KeepVertices(t.source, source);
    }
  }
  return absl::OkStatus();
}

}  // namespace posetransfer::pipeline
