#include "drivers/pixel/pixel_format.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstring>
#include <sstream>

namespace edgecarve {
namespace {

// OpenCV names Bayer codes after the second row's second and third pixels,
// so a sensor whose top-left 2x2 block is R G / G B is OpenCV's "BG".
int OpenCvBayerCode(PixelFormat format) {
  switch (format) {
    case PixelFormat::kBayerRggb8:
      return cv::COLOR_BayerBG2GRAY;
    case PixelFormat::kBayerBggr8:
      return cv::COLOR_BayerRG2GRAY;
    case PixelFormat::kBayerGrbg8:
      return cv::COLOR_BayerGB2GRAY;
    case PixelFormat::kBayerGbrg8:
      return cv::COLOR_BayerGR2GRAY;
    default:
      return -1;
  }
}

std::string SizeMessage(PixelFormat format, int width, int height, std::size_t expected,
                        std::size_t actual) {
  std::ostringstream s;
  s << "wrong-size " << ToString(format) << " frame: " << width << "x" << height << " needs "
    << expected << " bytes, got " << actual;
  return s.str();
}

std::string DecodeJpeg(const std::uint8_t* data, std::size_t size, int width, int height,
                       GrayImage* out) {
  // libjpeg warns and fills in grey for truncated data rather than failing,
  // so a frame without both markers is refused before decoding.
  if (size < 4 || data[0] != 0xFF || data[1] != 0xD8) {
    return "corrupt mjpeg frame: no JPEG start-of-image marker (" + std::to_string(size) +
           " bytes)";
  }
  std::size_t end = size;
  while (end > 2 && data[end - 1] == 0) --end;  // drivers pad frames with zeros
  if (end < 4 || data[end - 2] != 0xFF || data[end - 1] != 0xD9) {
    return "corrupt mjpeg frame: truncated, no end-of-image marker (" + std::to_string(size) +
           " bytes)";
  }
  cv::Mat decoded;
  try {
    const cv::Mat encoded(1, static_cast<int>(end), CV_8UC1, const_cast<std::uint8_t*>(data));
    decoded = cv::imdecode(encoded, cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception& e) {
    return std::string("corrupt mjpeg frame: ") + e.what();
  }
  if (decoded.empty()) return "corrupt mjpeg frame: JPEG decoder failed";
  if (decoded.cols != width || decoded.rows != height) {
    std::ostringstream s;
    s << "wrong-size mjpeg frame: decoded " << decoded.cols << "x" << decoded.rows
      << ", configured " << width << "x" << height;
    return s.str();
  }
  *out = GrayImage(width, height);
  for (int y = 0; y < height; ++y) {
    std::memcpy(out->data() + static_cast<std::size_t>(y) * width, decoded.ptr(y),
                static_cast<std::size_t>(width));
  }
  return {};
}

}  // namespace

const char* ToString(PixelFormat format) {
  switch (format) {
    case PixelFormat::kGrey8:
      return "grey";
    case PixelFormat::kYuyv:
      return "yuyv";
    case PixelFormat::kBayerRggb8:
      return "bayer_rggb8";
    case PixelFormat::kBayerBggr8:
      return "bayer_bggr8";
    case PixelFormat::kBayerGrbg8:
      return "bayer_grbg8";
    case PixelFormat::kBayerGbrg8:
      return "bayer_gbrg8";
    case PixelFormat::kMjpeg:
      return "mjpeg";
  }
  return "unknown";
}

std::optional<PixelFormat> ParsePixelFormat(std::string_view name) {
  if (name == "grey" || name == "gray" || name == "mono8") return PixelFormat::kGrey8;
  for (PixelFormat f : {PixelFormat::kYuyv, PixelFormat::kBayerRggb8, PixelFormat::kBayerBggr8,
                        PixelFormat::kBayerGrbg8, PixelFormat::kBayerGbrg8, PixelFormat::kMjpeg}) {
    if (name == ToString(f)) return f;
  }
  return std::nullopt;
}

int BytesPerPixel(PixelFormat format) {
  switch (format) {
    case PixelFormat::kYuyv:
      return 2;
    case PixelFormat::kMjpeg:
      return 0;
    default:
      return 1;
  }
}

std::size_t ExpectedFrameBytes(PixelFormat format, int width, int height, int stride_bytes) {
  const int bpp = BytesPerPixel(format);
  if (bpp == 0 || width <= 0 || height <= 0) return 0;
  const std::size_t row = static_cast<std::size_t>(width) * bpp;
  const std::size_t stride = stride_bytes > 0 ? static_cast<std::size_t>(stride_bytes) : row;
  // The last row needs only its pixels, not its padding.
  return stride * static_cast<std::size_t>(height - 1) + row;
}

std::string ConvertToGray(PixelFormat format, const std::uint8_t* data, std::size_t size, int width,
                          int height, int stride_bytes, GrayImage* out) {
  if (width <= 0 || height <= 0) {
    return "invalid frame geometry " + std::to_string(width) + "x" + std::to_string(height);
  }
  if (data == nullptr || size == 0) return std::string("empty ") + ToString(format) + " frame";
  if (format == PixelFormat::kMjpeg) return DecodeJpeg(data, size, width, height, out);

  if (format == PixelFormat::kYuyv && width % 2 != 0) {
    return "yuyv frame width " + std::to_string(width) + " is odd (4:2:2 needs pixel pairs)";
  }
  const int bpp = BytesPerPixel(format);
  const std::size_t row = static_cast<std::size_t>(width) * bpp;
  if (stride_bytes != 0 && static_cast<std::size_t>(stride_bytes) < row) {
    return "row stride " + std::to_string(stride_bytes) + " below the row size " +
           std::to_string(row) + " of a " + ToString(format) + " frame";
  }
  const std::size_t stride = stride_bytes > 0 ? static_cast<std::size_t>(stride_bytes) : row;
  const std::size_t expected = ExpectedFrameBytes(format, width, height, stride_bytes);
  // Drivers may hand over a full last-row stride, so anything from the packed
  // size up to height full strides is accepted; more or less is an error.
  if (size < expected || size > stride * static_cast<std::size_t>(height)) {
    return SizeMessage(format, width, height, expected, size);
  }
  if (out->width != width || out->height != height) *out = GrayImage(width, height);

  switch (format) {
    case PixelFormat::kGrey8:
      for (int y = 0; y < height; ++y) {
        std::memcpy(out->data() + static_cast<std::size_t>(y) * width, data + y * stride,
                    static_cast<std::size_t>(width));
      }
      return {};
    case PixelFormat::kYuyv:
      for (int y = 0; y < height; ++y) {
        const std::uint8_t* src = data + y * stride;
        std::uint8_t* dst = out->data() + static_cast<std::size_t>(y) * width;
        for (int x = 0; x < width; ++x) dst[x] = src[2 * x];
      }
      return {};
    default: {
      if (width < 2 || height < 2) return "bayer frame smaller than one 2x2 cell";
      const cv::Mat mosaic(height, width, CV_8UC1, const_cast<std::uint8_t*>(data), stride);
      cv::Mat grey(height, width, CV_8UC1, out->data());
      cv::cvtColor(mosaic, grey, OpenCvBayerCode(format));
      return {};
    }
  }
}

}  // namespace edgecarve
