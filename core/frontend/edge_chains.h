// Edge chains: 8-connected paths through a binary edge map, and their
// downsampling to edge-points.
//
// This is the paper's "downsample along the chains" (every n-th pixel of each
// chain), not every n-th edge pixel in raster order as the reference code
// does: points keep an even spacing along every contour whatever its
// orientation.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <vector>

#include "core/common/image.h"

namespace edgecarve {

// Pixels of one chain, each 8-adjacent to the previous one.
using EdgeChain = std::vector<Eigen::Vector2i>;

// Traces every non-zero pixel of an edge map into chains. Each pixel belongs
// to exactly one chain. A chain is grown from its seed (the first unvisited
// pixel in raster order) in both directions, so an open curve yields one chain
// from end to end whatever pixel seeded it; at a junction one branch continues
// the chain and the others become chains of their own. 4-neighbours are
// preferred over diagonal ones so a step never skips a pixel of the curve.
std::vector<EdgeChain> TraceEdgeChains(const std::uint8_t* edges, int width, int height,
                                       int stride);
std::vector<EdgeChain> TraceEdgeChains(const GrayImage& edges);

// Pixels 0, step, 2*step, ... of every chain with at least min_length pixels,
// chain after chain, in chain order.
std::vector<Eigen::Vector2f> DownsampleChains(const std::vector<EdgeChain>& chains, int step,
                                              int min_length);

}  // namespace edgecarve
