// A static 3-d tree for exact nearest-neighbour queries over a point set.
#ifndef POSETRANSFER_PIPELINE_GEOMETRY_KD_TREE_H_
#define POSETRANSFER_PIPELINE_GEOMETRY_KD_TREE_H_

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "pipeline/geometry/mesh.h"

namespace posetransfer::pipeline {

class KdTree {
 public:
  /// Builds the tree over the #P by 3 points `P` (copied). O(P log P).
  explicit KdTree(const Vertices& P);

  KdTree(const KdTree&) = delete;
  KdTree& operator=(const KdTree&) = delete;

  /// Index into P of the point nearest to `q` and its squared distance (in P's units^2).
  /// Ties go to any of the nearest points. Requires a non-empty point set.
  struct Neighbor {
    int32_t index = -1;
    double squared_distance = 0.0;
  };
  Neighbor Nearest(const Eigen::Vector3f& q) const;

  /// Replaces `nearest` with the min(k, #P) points nearest to `q`, nearest first; of
  /// equally near ones, the lower index first (so the result is exact and repeatable).
  /// Reusing `nearest` across queries saves its allocation.
  void KNearest(const Eigen::Vector3f& q, int k, std::vector<Neighbor>* nearest) const;

 private:
  struct Node {
    float split = 0.0f;
    int32_t point = -1;  // index into points_ / order_
    int32_t left = -1;   // child nodes, -1 when absent
    int32_t right = -1;
    int8_t axis = 0;
  };
  int32_t Build(int32_t begin, int32_t end);
  void Search(int32_t node, const Eigen::Vector3f& q, Neighbor* best) const;
  // Keeps the k nearest seen in `heap`, a max-heap on (squared distance, index).
  void SearchK(int32_t node, const Eigen::Vector3f& q, size_t k, std::vector<Neighbor>* heap) const;

  Vertices points_;
  std::vector<int32_t> order_;
  std::vector<Node> nodes_;
  int32_t root_ = -1;
};

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_GEOMETRY_KD_TREE_H_
