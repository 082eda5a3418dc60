#include "core/frontend/edge_chains.h"

#include <algorithm>
#include <cstddef>

namespace edgecarve {
namespace {

// 4-neighbours first, then diagonals.
constexpr int kDx[8] = {1, 0, -1, 0, 1, -1, -1, 1};
constexpr int kDy[8] = {0, 1, 0, -1, 1, 1, -1, -1};

class ChainTracer {
 public:
  ChainTracer(const std::uint8_t* edges, int width, int height, int stride)
      : edges_(edges),
        width_(width),
        height_(height),
        stride_(stride),
        visited_(static_cast<std::size_t>(width) * height, 0) {}

  std::vector<EdgeChain> Run() {
    std::vector<EdgeChain> chains;
    for (int y = 0; y < height_; ++y) {
      const std::uint8_t* row = edges_ + static_cast<std::ptrdiff_t>(y) * stride_;
      for (int x = 0; x < width_; ++x) {
        if (row[x] == 0 || Visited(x, y)) continue;
        chains.push_back(TraceFrom(x, y));
      }
    }
    return chains;
  }

 private:
  bool IsEdge(int x, int y) const {
    return x >= 0 && y >= 0 && x < width_ && y < height_ &&
           edges_[static_cast<std::ptrdiff_t>(y) * stride_ + x] != 0;
  }
  bool Visited(int x, int y) const {
    return visited_[static_cast<std::size_t>(y) * width_ + x] != 0;
  }
  void MarkVisited(int x, int y) { visited_[static_cast<std::size_t>(y) * width_ + x] = 1; }

  // Appends to *path the pixels reached by walking from (x, y) (already in
  // the path) through unvisited edge pixels.
  void Walk(int x, int y, EdgeChain* path) {
    for (;;) {
      bool moved = false;
      for (int k = 0; k < 8; ++k) {
        const int nx = x + kDx[k];
        const int ny = y + kDy[k];
        if (!IsEdge(nx, ny) || Visited(nx, ny)) continue;
        MarkVisited(nx, ny);
        path->emplace_back(nx, ny);
        x = nx;
        y = ny;
        moved = true;
        break;
      }
      if (!moved) return;
    }
  }

  EdgeChain TraceFrom(int x, int y) {
    MarkVisited(x, y);
    EdgeChain forward{Eigen::Vector2i(x, y)};
    Walk(x, y, &forward);
    EdgeChain backward;
    Walk(x, y, &backward);
    if (backward.empty()) return forward;
    std::reverse(backward.begin(), backward.end());
    backward.insert(backward.end(), forward.begin(), forward.end());
    return backward;
  }

  const std::uint8_t* edges_;
  int width_;
  int height_;
  int stride_;
  std::vector<std::uint8_t> visited_;
};

}  // namespace

std::vector<EdgeChain> TraceEdgeChains(const std::uint8_t* edges, int width, int height,
                                       int stride) {
  if (edges == nullptr || width <= 0 || height <= 0) return {};
  return ChainTracer(edges, width, height, stride).Run();
}

std::vector<EdgeChain> TraceEdgeChains(const GrayImage& edges) {
  return TraceEdgeChains(edges.data(), edges.width, edges.height, edges.width);
}

std::vector<Eigen::Vector2f> DownsampleChains(const std::vector<EdgeChain>& chains, int step,
                                              int min_length) {
  std::vector<Eigen::Vector2f> points;
  const std::size_t stride = static_cast<std::size_t>(std::max(1, step));
  for (const EdgeChain& chain : chains) {
    if (chain.size() < static_cast<std::size_t>(std::max(1, min_length))) continue;
    for (std::size_t i = 0; i < chain.size(); i += stride) {
      points.push_back(chain[i].cast<float>());
    }
  }
  return points;
}

}  // namespace edgecarve
