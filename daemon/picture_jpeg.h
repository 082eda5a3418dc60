// The camera picture of a view (daemon/map_view.h) as a JPEG with its
// edge-points drawn, for ?IMAGE. Encoded on the server thread, never by the
// core.
#pragma once

#include <string>

#include "daemon/map_view.h"

namespace edgecarve {

inline constexpr int kPictureJpegQuality = 80;  // OpenCV's IMWRITE_JPEG_QUALITY, 0..100

// Grey image in colour, each edge-point a small filled green disc.
std::string EncodePictureJpeg(const CameraPicture& picture, int quality = kPictureJpegQuality);

}  // namespace edgecarve
