#include "pipeline/geometry/kd_tree.h"

#include <algorithm>
#include <limits>
#include <numeric>

namespace posetransfer::pipeline {

KdTree::KdTree(const Vertices& P) : points_(P), order_(static_cast<size_t>(P.rows())) {
  std::iota(order_.begin(), order_.end(), 0);
  nodes_.reserve(order_.size());
  root_ = Build(0, static_cast<int32_t>(order_.size()));
}

int32_t KdTree::Build(int32_t begin, int32_t end) {
  if (begin >= end) return -1;
  // Split on the axis of largest spread for balanced cells on elongated shapes.
  Eigen::Array3f lo = Eigen::Array3f::Constant(std::numeric_limits<float>::max());
  Eigen::Array3f hi = -lo;
  for (int32_t i = begin; i < end; ++i) {
    const Eigen::Array3f p = points_.row(order_[i]).transpose().array();
    lo = lo.min(p);
    hi = hi.max(p);
  }
  int axis = 0;
  (hi - lo).maxCoeff(&axis);
  const int32_t mid = begin + (end - begin) / 2;
  std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                   [&](int32_t a, int32_t b) { return points_(a, axis) < points_(b, axis); });
  const int32_t id = static_cast<int32_t>(nodes_.size());
  nodes_.push_back({});
  nodes_[id].axis = static_cast<int8_t>(axis);
  nodes_[id].point = order_[mid];
  nodes_[id].split = points_(order_[mid], axis);
  const int32_t left = Build(begin, mid);
  const int32_t right = Build(mid + 1, end);
  nodes_[id].left = left;
  nodes_[id].right = right;
  return id;
}

void KdTree::Search(int32_t node, const Eigen::Vector3f& q, Neighbor* best) const {
  if (node < 0) return;
  const Node& n = nodes_[node];
  const double d2 = (points_.row(n.point).transpose() - q).cast<double>().squaredNorm();
  if (d2 < best->squared_distance) {
    best->squared_distance = d2;
    best->index = n.point;
  }
  const double delta = static_cast<double>(q[n.axis]) - n.split;
  Search(delta < 0 ? n.left : n.right, q, best);
  // The far side can only hold a closer point when the splitting plane is closer.
  if (delta * delta < best->squared_distance) Search(delta < 0 ? n.right : n.left, q, best);
}

KdTree::Neighbor KdTree::Nearest(const Eigen::Vector3f& q) const {
  Neighbor best;
  best.squared_distance = std::numeric_limits<double>::infinity();
  Search(root_, q, &best);
  return best;
}

namespace {
bool Nearer(const KdTree::Neighbor& a, const KdTree::Neighbor& b) {
  return a.squared_distance < b.squared_distance ||
         (a.squared_distance == b.squared_distance && a.index < b.index);
}
}  // namespace

void KdTree::SearchK(int32_t node, const Eigen::Vector3f& q, size_t k,
                     std::vector<Neighbor>* heap) const {
  if (node < 0) return;
  const Node& n = nodes_[node];
  const Neighbor candidate{n.point, (points_.row(n.point).transpose() - q).cast<double>().squaredNorm()};
  if (heap->size() < k) {
    heap->push_back(candidate);
    std::push_heap(heap->begin(), heap->end(), Nearer);
  } else if (Nearer(candidate, heap->front())) {
    std::pop_heap(heap->begin(), heap->end(), Nearer);
    heap->back() = candidate;
    std::push_heap(heap->begin(), heap->end(), Nearer);
  }
  const double delta = static_cast<double>(q[n.axis]) - n.split;
  SearchK(delta < 0 ? n.left : n.right, q, k, heap);
  // The far side can hold a nearer point (or an equally near one of lower index) only
  // when the splitting plane is no farther than the k-th nearest so far.
  if (heap->size() < k || delta * delta <= heap->front().squared_distance) {
    SearchK(delta < 0 ? n.right : n.left, q, k, heap);
  }
}

void KdTree::KNearest(const Eigen::Vector3f& q, int k, std::vector<Neighbor>* nearest) const {
  nearest->clear();
  if (k <= 0) return;
  SearchK(root_, q, static_cast<size_t>(k), nearest);
  std::sort_heap(nearest->begin(), nearest->end(), Nearer);
}

}  // namespace posetransfer::pipeline
