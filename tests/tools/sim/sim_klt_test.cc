// Canny edge points tracked with pyramidal KLT over rendered frames follow
// the motion that the ground-truth geometry and poses predict.
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "tools/sim/simulator.h"

namespace edgecarve::sim {
namespace {

cv::Mat ToMat(const GrayImage& image) {
  return cv::Mat(image.height, image.width, CV_8UC1, const_cast<std::uint8_t*>(image.data()))
      .clone();
}

double Median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values.empty() ? 1e9 : values[values.size() / 2];
}

// Depth is continuous around (x, y): not an occlusion contour, whose ground
// truth (foreground or background) would be ambiguous.
bool OnSmoothSurface(const Renderer& renderer, double x, double y, double z) {
  for (int dy = -3; dy <= 3; ++dy) {
    for (int dx = -3; dx <= 3; ++dx) {
      const auto other = renderer.SurfacePointInCamera(x + dx, y + dy);
      if (!other || std::abs(other->z() - z) > 0.05 * z) return false;
    }
  }
  return true;
}

TEST(SimKlt, EdgePointsTrackAlongTheGroundTruthMotion) {
  SimOptions options;
  options.frames = 6;
  options.lidar = false;
  options.seed = 3;
  Simulator sim(options);
  const PinholeIntrinsics& k = sim.GetRig().intrinsics;

  sim.PrepareFrame(0);
  cv::Mat previous = ToMat(sim.RenderImage());
  cv::Mat blurred, edges, min_eigen;
  cv::GaussianBlur(previous, blurred, cv::Size(7, 7), std::sqrt(2.0));
  cv::Canny(blurred, edges, 12, 30);
  // Edge points on straight edges slide along themselves (the aperture
  // problem, as on real footage); keep those with some 2D structure, as a
  // tracker's quality filter does.
  cv::cornerMinEigenVal(previous, min_eigen, 7);
  double max_eigen = 0.0;
  cv::minMaxLoc(min_eigen, nullptr, &max_eigen);
  std::vector<cv::Point2f> points;
  int edge_pixels = 0;
  constexpr int kBorder = 12;
  for (int y = kBorder; y < edges.rows - kBorder; ++y) {
    for (int x = kBorder; x < edges.cols - kBorder; ++x) {
      if (edges.at<std::uint8_t>(y, x) == 0 || edge_pixels++ % 4 != 0) continue;
      if (min_eigen.at<float>(y, x) < 0.05 * max_eigen) continue;
      const auto surface = sim.GetRenderer().SurfacePointInCamera(x, y);
      if (!surface || surface->z() > 60.0) continue;
      if (!OnSmoothSurface(sim.GetRenderer(), x, y, surface->z())) continue;
      points.emplace_back(static_cast<float>(x), static_cast<float>(y));
    }
  }
  ASSERT_GT(points.size(), 200u);

  // Per frame pair, the ground truth of a track is the surface point under
  // its previous position, moved by the true camera motion.
  std::vector<bool> alive(points.size(), true);
  std::vector<double> step_errors, flow_ratios;
  for (int frame = 1; frame < options.frames; ++frame) {
    std::vector<std::optional<Eigen::Vector3d>> anchors(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
      const auto surface = sim.GetRenderer().SurfacePointInCamera(points[i].x, points[i].y);
      if (surface) anchors[i] = sim.WorldFromCamera() * *surface;
    }
    sim.PrepareFrame(frame);
    const cv::Mat next = ToMat(sim.RenderImage());
    std::vector<cv::Point2f> tracked;
    std::vector<std::uint8_t> status;
    std::vector<float> error;
    cv::calcOpticalFlowPyrLK(
        previous, next, points, tracked, status, error, cv::Size(31, 31), 3,
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01));
    const Rigid3d camera_from_world = sim.WorldFromCamera().inverse();
    for (std::size_t i = 0; i < points.size(); ++i) {
      alive[i] = alive[i] && status[i] != 0 && anchors[i].has_value();
      if (!alive[i]) continue;
      const auto predicted = k.Project(camera_from_world * *anchors[i]);
      if (!predicted || !k.Contains(*predicted)) {
        alive[i] = false;
        continue;
      }
      const Eigen::Vector2d before(points[i].x, points[i].y), after(tracked[i].x, tracked[i].y);
      step_errors.push_back((after - *predicted).norm());
      const Eigen::Vector2d true_flow = *predicted - before;
      if (true_flow.norm() > 3.0)
        flow_ratios.push_back((after - before).dot(true_flow) / true_flow.squaredNorm());
    }
    points = tracked;
    previous = next;
  }
  const auto survivors = std::count(alive.begin(), alive.end(), true);
  EXPECT_GT(survivors, 150) << "edge points tracked over all 5 frames";
  EXPECT_GT(step_errors.size(), 800u);
  const double median_error = Median(step_errors);
  EXPECT_LT(median_error, 0.5) << "median frame-to-frame KLT error vs ground truth, px";
  // No systematic bias: the tracked flow has the true length on average.
  EXPECT_NEAR(Median(flow_ratios), 1.0, 0.05);
  RecordProperty("survivors", static_cast<int>(survivors));
  RecordProperty("median_step_error_px", std::to_string(median_error));
}

}  // namespace
}  // namespace edgecarve::sim
