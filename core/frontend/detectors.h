// Candidate points for new tracks on a keyframe: edge-points (Canny +
// chain downsampling), Harris or FAST corners, behind one function.
#pragma once

#include <Eigen/Core>

#include <vector>

#include "core/common/image.h"
#include "core/frontend/frontend_options.h"

namespace edgecarve {

// Canny edge map (255 on edges, 0 elsewhere) after the configured blur.
GrayImage DetectCannyEdges(const GrayImage& image, const EdgePointOptions& options);

// Candidates in a deterministic order: chain order for edge-points, strongest
// first for corners (ties by raster position). For edge-points, *gradients
// (when given) receives the Sobel gradient of the blurred image at each
// candidate; corners leave it empty (their gradient has no single direction).
std::vector<Eigen::Vector2f> DetectCandidates(const GrayImage& image, DetectorKind kind,
                                              const EdgePointOptions& edge_options,
                                              const CornerOptions& corner_options,
                                              std::vector<Eigen::Vector2f>* gradients = nullptr);

}  // namespace edgecarve
