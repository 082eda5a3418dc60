// Raw camera pixel formats and their conversion to the 8-bit grey images the
// core consumes. Every live camera driver (V4L2, Aravis) funnels its buffers
// through ConvertToGray, so format quirks are handled and tested once.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "core/common/image.h"

namespace edgecarve {

enum class PixelFormat {
  kGrey8,       // V4L2 GREY, GenICam Mono8
  kYuyv,        // YUYV 4:2:2 (Y0 U Y1 V), luma taken directly
  kBayerRggb8,  // 8-bit Bayer mosaics named by the 2x2 pattern at the top-left
  kBayerBggr8,
  kBayerGrbg8,
  kBayerGbrg8,
  kMjpeg,  // one JPEG per frame (USB cameras)
};

// Lower-case names used in configuration: "grey", "yuyv", "bayer_rggb8", ...,
// "mjpeg". ParsePixelFormat also accepts "mono8" and "gray".
const char* ToString(PixelFormat format);
std::optional<PixelFormat> ParsePixelFormat(std::string_view name);

// Bytes a tightly packed frame occupies when the row stride is stride_bytes
// (0 = tightly packed); 0 for compressed formats, whose size varies.
std::size_t ExpectedFrameBytes(PixelFormat format, int width, int height, int stride_bytes = 0);

// Bytes per pixel of the uncompressed formats (1 or 2); 0 for MJPEG.
int BytesPerPixel(PixelFormat format);

// Converts one raw frame to grey into *out (resized as needed, so a caller can
// reuse the image without reallocating). stride_bytes = 0 means tightly
// packed. Returns an empty string on success, else a message naming the
// format, the expected and the actual size: wrong-size buffers and corrupt
// JPEG data are rejected, never read out of bounds.
std::string ConvertToGray(PixelFormat format, const std::uint8_t* data, std::size_t size, int width,
                          int height, int stride_bytes, GrayImage* out);

}  // namespace edgecarve
