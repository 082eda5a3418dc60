#include "core/frontend/detectors.h"

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>

#include "core/frontend/edge_chains.h"

namespace edgecarve {
namespace {

cv::Mat Wrap(const GrayImage& image) {
  // OpenCV only reads through this header; the const_cast never writes.
  return cv::Mat(image.height, image.width, CV_8UC1, const_cast<std::uint8_t*>(image.data()));
}

void BlurAndCanny(const cv::Mat& image, const EdgePointOptions& options, cv::Mat* blurred,
                  cv::Mat* edges) {
  if (options.blur_kernel_px > 1) {
    cv::GaussianBlur(image, *blurred, cv::Size(options.blur_kernel_px, options.blur_kernel_px),
                     options.blur_sigma_px, options.blur_sigma_px, cv::BORDER_REFLECT_101);
  } else {
    *blurred = image;
  }
  cv::Canny(*blurred, *edges, options.canny_low_ratio * options.canny_high, options.canny_high, 3,
            false);
}

// 3x3 Sobel gradient of the blurred image at one pixel (border pixels use the
// nearest inside neighbourhood).
Eigen::Vector2f SobelAt(const cv::Mat& blurred, int x, int y) {
  x = std::clamp(x, 1, blurred.cols - 2);
  y = std::clamp(y, 1, blurred.rows - 2);
  auto at = [&](int dx, int dy) {
    return static_cast<float>(blurred.at<std::uint8_t>(y + dy, x + dx));
  };
  const float gx =
      (at(1, -1) + 2.0F * at(1, 0) + at(1, 1)) - (at(-1, -1) + 2.0F * at(-1, 0) + at(-1, 1));
  const float gy =
      (at(-1, 1) + 2.0F * at(0, 1) + at(1, 1)) - (at(-1, -1) + 2.0F * at(0, -1) + at(1, -1));
  return {gx, gy};
}

std::vector<Eigen::Vector2f> EdgePoints(const cv::Mat& image, const EdgePointOptions& options,
                                        std::vector<Eigen::Vector2f>* gradients) {
  cv::Mat blurred;
  cv::Mat edges;
  BlurAndCanny(image, options, &blurred, &edges);
  const auto chains = TraceEdgeChains(edges.ptr<std::uint8_t>(), edges.cols, edges.rows,
                                      static_cast<int>(edges.step));
  std::vector<Eigen::Vector2f> points =
      DownsampleChains(chains, options.chain_step_px, options.min_chain_length_px);
  if (gradients != nullptr) {
    gradients->clear();
    gradients->reserve(points.size());
    for (const auto& p : points) {
      gradients->push_back(SobelAt(blurred, static_cast<int>(p.x()), static_cast<int>(p.y())));
    }
  }
  return points;
}

std::vector<Eigen::Vector2f> Harris(const cv::Mat& image, const CornerOptions& options) {
  std::vector<cv::Point2f> corners;
  cv::goodFeaturesToTrack(image, corners, options.max_corners, options.harris_quality,
                          options.harris_min_distance_px, cv::noArray(),
                          options.harris_block_size_px, true, options.harris_k);
  std::vector<Eigen::Vector2f> points;
  points.reserve(corners.size());
  for (const auto& c : corners) points.emplace_back(c.x, c.y);
  return points;
}

std::vector<Eigen::Vector2f> Fast(const cv::Mat& image, const CornerOptions& options) {
  std::vector<cv::KeyPoint> keypoints;
  cv::FAST(image, keypoints, options.fast_threshold, true);
  std::stable_sort(keypoints.begin(), keypoints.end(), [](const auto& a, const auto& b) {
    if (a.response != b.response) return a.response > b.response;
    if (a.pt.y != b.pt.y) return a.pt.y < b.pt.y;
    return a.pt.x < b.pt.x;
  });
  if (keypoints.size() > static_cast<std::size_t>(options.max_corners)) {
    keypoints.resize(static_cast<std::size_t>(options.max_corners));
  }
  std::vector<Eigen::Vector2f> points;
  points.reserve(keypoints.size());
  for (const auto& k : keypoints) points.emplace_back(k.pt.x, k.pt.y);
  return points;
}

}  // namespace

GrayImage DetectCannyEdges(const GrayImage& image, const EdgePointOptions& options) {
  GrayImage out(image.width, image.height);
  if (image.empty()) return out;
  cv::Mat blurred;
  cv::Mat edges;
  BlurAndCanny(Wrap(image), options, &blurred, &edges);
  for (int y = 0; y < edges.rows; ++y) {
    std::copy_n(edges.ptr<std::uint8_t>(y), edges.cols,
                out.data() + static_cast<std::size_t>(y) * out.width);
  }
  return out;
}

std::vector<Eigen::Vector2f> DetectCandidates(const GrayImage& image, DetectorKind kind,
                                              const EdgePointOptions& edge_options,
                                              const CornerOptions& corner_options,
                                              std::vector<Eigen::Vector2f>* gradients) {
  if (gradients != nullptr) gradients->clear();
  if (image.empty()) return {};
  const cv::Mat mat = Wrap(image);
  switch (kind) {
    case DetectorKind::kEdgePoints:
      return EdgePoints(mat, edge_options, gradients);
    case DetectorKind::kHarris:
      return Harris(mat, corner_options);
    case DetectorKind::kFast:
      return Fast(mat, corner_options);
  }
  return {};
}

}  // namespace edgecarve
