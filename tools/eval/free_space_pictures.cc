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
#include "tools/eval/outputs.h"

namespace edgecarve::eval {
namespace {

constexpr int kMaxMapPixels = 4000;  // longest side of the top-down map
constexpr int kMarginPixels = 20;
constexpr int kLegendPixels = 30;
constexpr int kMapLegendPixels = 45;
constexpr double kShortfallMaxM = 10.0;  // top colour of the top-down map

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
  // The mesh within reach of the cameras, the camera path and every
  // blocked hit.
  Eigen::AlignedBox2d reach;
  for (const CameraView& view : views) {
    const Eigen::Vector2d c = view.world_from_camera.translation().head<2>();
    reach.extend(c - Eigen::Vector2d::Constant(max_range_m));
    reach.extend(c + Eigen::Vector2d::Constant(max_range_m));
  }
  Eigen::AlignedBox2d box;
  for (const CameraView& view : views) box.extend(view.world_from_camera.translation().head<2>());
  for (const Eigen::Vector3d& v : mesh.vertices) {
    if (reach.contains(v.head<2>())) box.extend(v.head<2>());
  }
  std::vector<const LaserRay*> blocked;
  for (const LaserRay& ray : tests.rays) {
    if (ray.laser != RayClass::kBlocked) continue;
    blocked.push_back(&ray);
    box.extend(ray.laser_hit.head<2>().cast<double>());
  }
  // The larger shortfalls drawn last, on top.
  std::stable_sort(blocked.begin(), blocked.end(), [](const LaserRay* a, const LaserRay* b) {
    return a->laser_short_m < b->laser_short_m;
  });
  const Eigen::Vector2d size = box.sizes();
  double scale = metres_per_pixel;
  if (size.maxCoeff() / scale > kMaxMapPixels) scale = size.maxCoeff() / kMaxMapPixels;
  const int width = static_cast<int>(std::ceil(size.x() / scale)) + 1 + 2 * kMarginPixels;
  const int map_height = static_cast<int>(std::ceil(size.y() / scale)) + 1 + 2 * kMarginPixels;
  cv::Mat picture(map_height + kMapLegendPixels, std::max(width, 760), CV_8UC3,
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
      near = near || reach.contains(p);
      corners[i] = to_pixel(p);
    }
    if (near) cv::fillConvexPoly(picture, corners, 3, cv::Scalar(90, 90, 90), cv::LINE_8);
  }
  for (std::size_t k = 1; k < views.size(); ++k) {
    cv::line(picture, to_pixel(views[k - 1].world_from_camera.translation().head<2>()),
             to_pixel(views[k].world_from_camera.translation().head<2>()),
             cv::Scalar(255, 255, 255), 2, cv::LINE_AA);
  }
  for (const LaserRay* ray : blocked) {
    const cv::Point p = to_pixel(ray->laser_hit.head<2>().cast<double>());
    if (p.x >= 0 && p.y >= 0 && p.x < picture.cols && p.y < map_height) {
      const auto rgb = ErrorColor(ray->laser_short_m, kShortfallMaxM);
      picture.at<cv::Vec3b>(p.y, p.x) = cv::Vec3b(rgb[2], rgb[1], rgb[0]);
    }
  }
  // Colour bar with its scale.
  const int bar_width = std::min(picture.cols - 2 * kMarginPixels, 256);
  const int bar_top = map_height + 6;
  for (int x = 0; x < bar_width; ++x) {
    const auto rgb = ErrorColor(kShortfallMaxM * x / std::max(bar_width - 1, 1), kShortfallMaxM);
    cv::line(picture, cv::Point(kMarginPixels + x, bar_top),
             cv::Point(kMarginPixels + x, bar_top + 12), cv::Scalar(rgb[2], rgb[1], rgb[0]));
  }
  std::ostringstream label;
  label.precision(2);
  label << std::fixed << "first hits of " << blocked.size()
        << " blocked laser rays, colour: metres short of the return (0-" << kShortfallMaxM << "); "
        << scale << " m/pixel";
  cv::putText(picture, label.str(), cv::Point(kMarginPixels, bar_top + 30),
              cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
  WritePng(picture, png_path);
}

}  // namespace edgecarve::eval
