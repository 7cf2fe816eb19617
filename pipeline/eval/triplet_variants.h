// Harder versions of real pose-transfer triplets, made from the triplets themselves: what
// clients upload beyond a development set's characters (coarse meshes, characters without
// a head). A variant's truth loses the same vertices as its source (and stays exact) or
// merges them the same way (a merged vertex's truth is the mean of its vertices' truths).
#ifndef POSETRANSFER_PIPELINE_EVAL_TRIPLET_VARIANTS_H_
#define POSETRANSFER_PIPELINE_EVAL_TRIPLET_VARIANTS_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "pipeline/geometry/mesh.h"

namespace posetransfer::pipeline {

/// One pose-transfer triplet (+Y up, any unit).
struct Triplet {
  std::string id;
  Mesh source;  // keeps its identity
  Mesh target;  // gives its pose
  Mesh truth;   // the source's vertices, in the source's order, in the target's pose
};

enum class TripletVariant {
  kAsIs,
  /// Every mesh merged on a grid of kLowPolyCells cells along its longest side
  /// (GridClusters, MergeClusters); the truth merges as its source does.
  kLowPoly,
  /// Every character without its head (HeadVertices over all of that character's meshes
  /// in the set); the truth loses its source's vertices.
  kHeadless,
};
inline constexpr int kLowPolyCells = 24;

/// "" -> kAsIs, "lowpoly", "headless"; InvalidArgument otherwise.
absl::StatusOr<TripletVariant> ParseTripletVariant(absl::string_view text);

/// Applies `variant` to every triplet. A character is the set of meshes with one vertex
/// and face count; kHeadless needs 3 meshes of each character at least (InvalidArgument
/// naming the triplet otherwise) and InvalidArgument when a source and its truth differ in
/// vertex count.
absl::Status ApplyTripletVariant(TripletVariant variant, std::vector<Triplet>& triplets);

/// Grid cell of each vertex of V (#V by 3): cells of side (longest bounding-box side) /
/// `cells` (>= 1). label[i] in [0, count), numbered in order of each cell's first vertex.
struct VertexClusters {
  std::vector<int> label;
  int count = 0;
};
VertexClusters GridClusters(const Vertices& V, int cells);

/// `mesh` with each cluster's vertices merged into their mean, vertex c for cluster c;
/// faces left with fewer than 3 distinct corners, and repeats of a face, are dropped.
Mesh MergeClusters(const Mesh& mesh, const VertexClusters& clusters);

/// `mesh` without the vertices i where !keep[i] (#V entries) and the faces that used them;
/// the rest keep their order.
Mesh KeepVertices(const Mesh& mesh, const std::vector<bool>& keep);

/// The head of a character seen in several poses (#V by 3 each, one vertex order, +Y up):
/// true for the vertices that lie above `fraction` of their mesh's height (from its lowest
/// vertex) in more than half of the poses. A raised arm or a lying pose is in the top band
/// in few poses; the head in most.
std::vector<bool> HeadVertices(const std::vector<const Vertices*>& poses, double fraction = 0.84);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_EVAL_TRIPLET_VARIANTS_H_
