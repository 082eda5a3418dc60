#include "daemon/picture_jpeg.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/common/error.h"

namespace edgecarve {

std::string EncodePictureJpeg(const CameraPicture& picture, int quality) {
  const GrayImage& image = picture.image;
  if (image.empty()) throw InputError("IMAGE", "no picture");
  const cv::Mat grey(image.height, image.width, CV_8UC1, const_cast<std::uint8_t*>(image.data()));
  cv::Mat colour;
  cv::cvtColor(grey, colour, cv::COLOR_GRAY2BGR);
  for (const Eigen::Vector2f& p : picture.edge_points) {
    cv::circle(colour, cv::Point(cvRound(p.x()), cvRound(p.y())), 2, cv::Scalar(0, 255, 0),
               cv::FILLED, cv::LINE_8);
  }
  std::vector<std::uint8_t> bytes;
  if (!cv::imencode(".jpg", colour, bytes, {cv::IMWRITE_JPEG_QUALITY, quality})) {
    throw InputError("IMAGE", "JPEG encoding failed");
  }
  return std::string(bytes.begin(), bytes.end());
}

}  // namespace edgecarve
