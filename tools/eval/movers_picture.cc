// Picture of points over a camera image (points removed as moving).
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

#include "core/common/error.h"
#include "tools/eval/movers.h"

namespace edgecarve::eval {

void WritePointsView(const std::vector<Eigen::Vector3d>& points_in_world,
                     const PinholeIntrinsics& intrinsics, const Rigid3d& camera_from_world,
                     const GrayImage* image, const std::string& label,
                     const std::filesystem::path& png_path) {
  constexpr int kLegendPixels = 30;
  cv::Mat grey(intrinsics.height, intrinsics.width, CV_8UC1, cv::Scalar(0));
  if (image != nullptr && image->width == intrinsics.width && image->height == intrinsics.height) {
    cv::Mat(image->height, image->width, CV_8UC1, const_cast<std::uint8_t*>(image->data()))
        .copyTo(grey);
  }
  cv::Mat picture(intrinsics.height + kLegendPixels, intrinsics.width, CV_8UC3,
                  cv::Scalar(30, 30, 30));
  cv::Mat top = picture(cv::Rect(0, 0, intrinsics.width, intrinsics.height));
  cv::cvtColor(grey, top, cv::COLOR_GRAY2BGR);
  int drawn = 0;
  for (const Eigen::Vector3d& p : points_in_world) {
    const Eigen::Vector3d c = camera_from_world * p;
    const auto pixel = intrinsics.Project(c);
    if (!pixel || c.z() <= 0.0 || !intrinsics.Contains(*pixel)) continue;
    ++drawn;
    cv::circle(top,
               cv::Point(static_cast<int>(std::lround(pixel->x())),
                         static_cast<int>(std::lround(pixel->y()))),
               3, cv::Scalar(0, 0, 255), 1, cv::LINE_AA);
  }
  cv::putText(picture, label + ": " + std::to_string(drawn) + " in view (red)",
              cv::Point(10, intrinsics.height + 20), cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
  if (!cv::imwrite(png_path.string(), picture)) {
    throw InputError(png_path.string(), "cannot write PNG");
  }
}

}  // namespace edgecarve::eval
