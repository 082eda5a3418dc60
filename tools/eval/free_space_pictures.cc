// Pictures of the free-space tests (declared in free_space.h).
#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/common/error.h"
#include "tools/eval/free_space.h"

namespace edgecarve::eval {
namespace {

constexpr int kMaxMapPixels = 4000;  // longest side of the top-down map
constexpr int kMarginPixels = 20;
constexpr int kLegendPixels = 30;

cv::Scalar ClassColor(RayClass c) {  // BGR
  switch (c) {
    case RayClass::kBlocked:
      return {0, 0, 255};
    case RayClass::kAgree:
      return {0, 200, 0};
    case RayClass::kBeyond:
      return {255, 80, 0};
  }
  return {255, 255, 255};
}

void WritePng(const cv::Mat& picture, const std::filesystem::path& path) {
  if (!cv::imwrite(path.string(), picture)) throw InputError(path.string(), "cannot write PNG");
}

}  // namespace

void WriteFreeSpaceView(const LaserRayTests& tests, std::size_t view,
                        const PinholeIntrinsics& intrinsics, const GrayImage* image,
                        const std::filesystem::path& png_path) {
  cv::Mat grey(intrinsics.height, intrinsics.width, CV_8UC1, cv::Scalar(0));
  if (image != nullptr && image->width == intrinsics.width && image->height == intrinsics.height) {
    cv::Mat(image->height, image->width, CV_8UC1, const_cast<std::uint8_t*>(image->data()))
        .copyTo(grey);
  }
  cv::Mat picture(intrinsics.height + kLegendPixels, intrinsics.width, CV_8UC3,
                  cv::Scalar(30, 30, 30));
  cv::Mat top = picture(cv::Rect(0, 0, intrinsics.width, intrinsics.height));
  cv::cvtColor(grey, top, cv::COLOR_GRAY2BGR);
  ClassCounts counts;
  // Blocked last, so that it stays visible where returns crowd.
  for (const RayClass c : {RayClass::kBeyond, RayClass::kAgree, RayClass::kBlocked}) {
    for (const LaserRay& ray : tests.rays) {
      if (ray.view != view || ray.laser != c) continue;
      counts.Add(c);
      cv::circle(
          top,
          cv::Point(static_cast<int>(std::lround(ray.u)), static_cast<int>(std::lround(ray.v))), 1,
          ClassColor(c), cv::FILLED);
    }
  }
  std::ostringstream label;
  label.precision(1);
  label << std::fixed << "frame " << tests.laser.per_frame[view].frame << ": laser rays "
        << counts.rays() << ", blocked (red) " << 100.0 * counts.BlockedShare()
        << " %, agree (green) " << 100.0 * counts.AgreeShare() << " %, beyond (blue) "
        << 100.0 * counts.BeyondShare() << " %";
  cv::putText(picture, label.str(), cv::Point(10, intrinsics.height + 20), cv::FONT_HERSHEY_SIMPLEX,
              0.5, cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
  WritePng(picture, png_path);
}

void WriteBlockedTopDown(const TriangleMesh& mesh, const LaserRayTests& tests,
                         const std::vector<CameraView>& views, double max_range_m,
                         double metres_per_pixel, const std::filesystem::path& png_path) {
  // What the cameras could reach, plus every blocked hit.
  Eigen::AlignedBox2d box;
  for (const CameraView& view : views) {
    const Eigen::Vector2d c = view.world_from_camera.translation().head<2>();
    box.extend(c - Eigen::Vector2d::Constant(max_range_m));
    box.extend(c + Eigen::Vector2d::Constant(max_range_m));
  }
  for (const LaserRay& ray : tests.rays) {
    if (ray.laser == RayClass::kBlocked) box.extend(ray.laser_hit.head<2>().cast<double>());
  }
  const Eigen::Vector2d size = box.sizes();
  double scale = metres_per_pixel;
  if (size.maxCoeff() / scale > kMaxMapPixels) scale = size.maxCoeff() / kMaxMapPixels;
  const int width = static_cast<int>(std::ceil(size.x() / scale)) + 1 + 2 * kMarginPixels;
  const int map_height = static_cast<int>(std::ceil(size.y() / scale)) + 1 + 2 * kMarginPixels;
  cv::Mat picture(map_height + kLegendPixels, std::max(width, 480), CV_8UC3,
                  cv::Scalar(30, 30, 30));
  auto to_pixel = [&](const Eigen::Vector2d& p) {
    return cv::Point(
        kMarginPixels + static_cast<int>(std::lround((p.x() - box.min().x()) / scale)),
        kMarginPixels + static_cast<int>(std::lround((box.max().y() - p.y()) / scale)));
  };
  for (const auto& tri : mesh.triangles) {
    cv::Point corners[3];
    bool near = false;
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector2d p = mesh.vertices[tri[i]].head<2>();
      near = near || box.contains(p);
      corners[i] = to_pixel(p);
    }
    if (near) cv::fillConvexPoly(picture, corners, 3, cv::Scalar(90, 90, 90), cv::LINE_8);
  }
  for (std::size_t k = 1; k < views.size(); ++k) {
    cv::line(picture, to_pixel(views[k - 1].world_from_camera.translation().head<2>()),
             to_pixel(views[k].world_from_camera.translation().head<2>()),
             cv::Scalar(255, 255, 255), 2, cv::LINE_AA);
  }
  std::size_t blocked = 0;
  for (const LaserRay& ray : tests.rays) {
    if (ray.laser != RayClass::kBlocked) continue;
    ++blocked;
    const cv::Point p = to_pixel(ray.laser_hit.head<2>().cast<double>());
    if (p.x >= 0 && p.y >= 0 && p.x < picture.cols && p.y < map_height) {
      picture.at<cv::Vec3b>(p.y, p.x) = cv::Vec3b(0, 0, 255);
    }
  }
  std::ostringstream label;
  label.precision(2);
  label << std::fixed << "first hits of " << blocked
        << " blocked laser rays (red), mesh (grey), camera path (white); " << scale
        << " m/pixel, north up";
  cv::putText(picture, label.str(), cv::Point(10, map_height + 20), cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
  WritePng(picture, png_path);
}

}  // namespace edgecarve::eval
