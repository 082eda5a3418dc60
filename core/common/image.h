// 8-bit grey image owned by value; the only image type in core's public API.
//
// Row-major, tightly packed (stride == width). OpenCV stays inside .cc files:
// wrap with cv::Mat(height, width, CV_8UC1, data()) without copying.
#pragma once

#include <cstdint>
#include <vector>

#include "core/common/time.h"

namespace edgecarve {

struct GrayImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;  // width * height bytes

  GrayImage() = default;
  GrayImage(int w, int h) : width(w), height(h), pixels(static_cast<std::size_t>(w) * h) {}

  bool empty() const { return pixels.empty(); }
  std::uint8_t* data() { return pixels.data(); }
  const std::uint8_t* data() const { return pixels.data(); }
  std::uint8_t at(int x, int y) const { return pixels[static_cast<std::size_t>(y) * width + x]; }
};

// One camera frame as the core receives it.
struct Frame {
  TimestampNs time_ns = 0;     // exposure mid-point on the common clock
  std::uint64_t sequence = 0;  // source frame counter (gaps = drops upstream)
  GrayImage image;
};

}  // namespace edgecarve
