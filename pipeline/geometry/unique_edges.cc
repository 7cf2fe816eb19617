#include "pipeline/geometry/unique_edges.h"

#include <algorithm>
#include <utility>
#include <vector>

namespace posetransfer::pipeline {

Edges UniqueEdges(const Faces& F) {
  std::vector<std::pair<int32_t, int32_t>> edges;
  edges.reserve(static_cast<size_t>(F.rows()) * 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const int32_t a = F(f, c);
      const int32_t b = F(f, (c + 1) % 3);
      if (a == b) continue;
      edges.emplace_back(std::min(a, b), std::max(a, b));
    }
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  Edges E(static_cast<Eigen::Index>(edges.size()), 2);
  for (size_t e = 0; e < edges.size(); ++e) {
    E(static_cast<Eigen::Index>(e), 0) = edges[e].first;
    E(static_cast<Eigen::Index>(e), 1) = edges[e].second;
  }
  return E;
}

}  // namespace posetransfer::pipeline
