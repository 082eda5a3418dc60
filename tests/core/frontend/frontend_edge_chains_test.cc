#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/common/image.h"
#include "core/frontend/detectors.h"
#include "core/frontend/edge_chains.h"

namespace edgecarve {
namespace {

// Draws with OpenCV into a GrayImage (255 on the curve, 0 elsewhere).
template <typename DrawFn>
GrayImage Drawn(int width, int height, DrawFn draw) {
  GrayImage image(width, height);
  cv::Mat mat(height, width, CV_8UC1, image.data());
  draw(mat);
  return image;
}

int EdgePixels(const GrayImage& image) {
  return static_cast<int>(std::count_if(image.pixels.begin(), image.pixels.end(),
                                        [](std::uint8_t v) { return v != 0; }));
}

// Consecutive kept points of one chain lie step pixel-steps apart along the
// curve: between step (straight) and step * sqrt(2) (diagonal) apart in the
// image, shortened slightly by curvature.
void ExpectSpacedAlongChain(const std::vector<Eigen::Vector2f>& points, int step,
                            double min_factor) {
  ASSERT_GE(points.size(), 2U);
  for (std::size_t i = 1; i < points.size(); ++i) {
    const double d = (points[i] - points[i - 1]).norm();
    EXPECT_GE(d, min_factor * step) << "between points " << i - 1 << " and " << i;
    EXPECT_LE(d, step * std::sqrt(2.0) + 1e-6) << "between points " << i - 1 << " and " << i;
  }
}

TEST(EdgeChainsTest, StraightLineGivesEvenlySpacedPoints) {
  const GrayImage image = Drawn(200, 100, [](cv::Mat& m) {
    cv::line(m, {10, 50}, {110, 50}, cv::Scalar(255), 1, cv::LINE_8);
  });
  const auto chains = TraceEdgeChains(image);
  ASSERT_EQ(chains.size(), 1U);
  EXPECT_EQ(chains[0].size(), 101U);
  const auto points = DownsampleChains(chains, 10, 10);
  ASSERT_EQ(points.size(), 11U);
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_EQ(points[i].y(), 50.0F);
    EXPECT_EQ(points[i].x(), 10.0F + 10.0F * static_cast<float>(i));
  }
}

TEST(EdgeChainsTest, CircleIsOneChainSampledAlongItsArc) {
  const GrayImage image = Drawn(300, 300, [](cv::Mat& m) {
    cv::circle(m, {150, 150}, 100, cv::Scalar(255), 1, cv::LINE_8);
  });
  const auto chains = TraceEdgeChains(image);
  ASSERT_EQ(chains.size(), 1U);
  EXPECT_EQ(static_cast<int>(chains[0].size()), EdgePixels(image));
  for (int step : {10, 40}) {
    const auto points = DownsampleChains(chains, step, 10);
    EXPECT_EQ(points.size(), (chains[0].size() + step - 1) / step);
    ExpectSpacedAlongChain(points, step, 0.95);
    for (const auto& p : points) {
      EXPECT_NEAR((p - Eigen::Vector2f(150.0F, 150.0F)).norm(), 100.0F, 1.0F);
    }
  }
}

TEST(EdgeChainsTest, RectangleFollowsTheOutlineNotRasterOrder) {
  const GrayImage image = Drawn(200, 150, [](cv::Mat& m) {
    cv::rectangle(m, cv::Point(20, 30), cv::Point(160, 110), cv::Scalar(255), 1, cv::LINE_8);
  });
  const auto chains = TraceEdgeChains(image);
  ASSERT_EQ(chains.size(), 1U);
  EXPECT_EQ(static_cast<int>(chains[0].size()), 2 * (140 + 80));
  const auto points = DownsampleChains(chains, 10, 10);
  EXPECT_EQ(points.size(), 44U);
  // Around the corners the chord of 10 pixel-steps is >= 10 / sqrt(2).
  ExpectSpacedAlongChain(points, 10, 1.0 / std::sqrt(2.0) - 1e-6);
  // Raster order would jump from the left to the right side on every row of
  // the vertical sides; the chain order never jumps.
  std::vector<Eigen::Vector2f> raster;
  for (int y = 0, n = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      if (image.at(x, y) != 0 && n++ % 10 == 0) raster.emplace_back(x, y);
    }
  }
  float raster_max_gap = 0.0F;
  for (std::size_t i = 1; i < raster.size(); ++i) {
    raster_max_gap = std::max(raster_max_gap, (raster[i] - raster[i - 1]).norm());
  }
  EXPECT_GT(raster_max_gap, 100.0F);
}

TEST(EdgeChainsTest, ArchSeededInTheMiddleIsTracedEndToEnd) {
  // The raster-first pixel of an arch is its apex, in the middle of the curve.
  const GrayImage image = Drawn(300, 200, [](cv::Mat& m) {
    cv::ellipse(m, cv::Point(150, 150), cv::Size(100, 100), 0.0, 180.0, 360.0, cv::Scalar(255), 1,
                cv::LINE_8);
  });
  const auto chains = TraceEdgeChains(image);
  ASSERT_EQ(chains.size(), 1U);
  EXPECT_EQ(static_cast<int>(chains[0].size()), EdgePixels(image));
  // The ends of the chain are the two feet of the arch.
  const Eigen::Vector2i a = chains[0].front();
  const Eigen::Vector2i b = chains[0].back();
  EXPECT_EQ(std::min(a.x(), b.x()), 50);
  EXPECT_EQ(std::max(a.x(), b.x()), 250);
  for (std::size_t i = 1; i < chains[0].size(); ++i) {
    EXPECT_LE((chains[0][i] - chains[0][i - 1]).cwiseAbs().maxCoeff(), 1);
  }
  // The arc is drawn as a polyline: its kinks shorten some chords a little.
  ExpectSpacedAlongChain(DownsampleChains(chains, 10, 10), 10, 0.9);
}

TEST(EdgeChainsTest, SeparateShapesAndShortChains) {
  const GrayImage image = Drawn(200, 200, [](cv::Mat& m) {
    cv::line(m, {10, 10}, {60, 10}, cv::Scalar(255), 1, cv::LINE_8);
    cv::line(m, {10, 100}, {10, 180}, cv::Scalar(255), 1, cv::LINE_8);
    cv::line(m, {150, 150}, {153, 150}, cv::Scalar(255), 1, cv::LINE_8);  // 4 px: noise
  });
  const auto chains = TraceEdgeChains(image);
  ASSERT_EQ(chains.size(), 3U);
  const auto points = DownsampleChains(chains, 10, 10);
  // 51 px -> 6 points, 81 px -> 9 points, the 4 px chain is dropped.
  EXPECT_EQ(points.size(), 15U);
}

TEST(EdgeChainsTest, CannyOnAFilledSquareGivesPointsOnItsOutline) {
  GrayImage image = Drawn(200, 200, [](cv::Mat& m) {
    cv::rectangle(m, cv::Point(50, 60), cv::Point(150, 140), cv::Scalar(200), cv::FILLED);
  });
  EdgePointOptions options;
  const GrayImage edges = DetectCannyEdges(image, options);
  EXPECT_GT(EdgePixels(edges), 300);
  const auto points = DetectCandidates(image, DetectorKind::kEdgePoints, options, CornerOptions());
  // Outline about 2 * (100 + 80) pixels long: about 36 points at step 10.
  EXPECT_GE(points.size(), 30U);
  EXPECT_LE(points.size(), 45U);
  for (const auto& p : points) {
    const float dx = std::min(std::abs(p.x() - 50.0F), std::abs(p.x() - 150.0F));
    const float dy = std::min(std::abs(p.y() - 60.0F), std::abs(p.y() - 140.0F));
    EXPECT_LE(std::min(dx, dy), 2.0F) << p.transpose();
  }
  // Exactly sharp corners give FAST equal scores on neighbouring pixels, which
  // its non-maximum suppression removes all together: soften them first.
  cv::Mat mat(image.height, image.width, CV_8UC1, image.data());
  cv::GaussianBlur(mat, mat, cv::Size(5, 5), 1.5);
  for (DetectorKind kind : {DetectorKind::kHarris, DetectorKind::kFast}) {
    const auto corners = DetectCandidates(image, kind, options, CornerOptions());
    ASSERT_FALSE(corners.empty()) << ToString(kind);
    // Corners of the square are among the detections.
    const auto near_corner = std::count_if(corners.begin(), corners.end(), [](const auto& p) {
      return (p - Eigen::Vector2f(50.0F, 60.0F)).norm() < 4.0F ||
             (p - Eigen::Vector2f(150.0F, 140.0F)).norm() < 4.0F;
    });
    EXPECT_GE(near_corner, 2) << ToString(kind);
  }
}

}  // namespace
}  // namespace edgecarve
