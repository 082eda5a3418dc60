// Text export of the back-end input (cameras, points, visibility), so that
// other meshers can be run on exactly the same data.
//
// Format "edgecarve-map-input 1", one record per line, '#' lines ignored:
//   edgecarve-map-input 1
//   camera <id> <time_ns> <tx> <ty> <tz> <qw> <qx> <qy> <qz>
//   point <id> <x> <y> <z> <mean_reprojection_error_px> <n> <camera id> x n
//   end_update
// Each MapUpdate is its cameras and points followed by "end_update".
// Coordinates are world_from_camera translation and rotation quaternion
// (Hamilton, w first), metres, each number in the shortest form that reads
// back to the same value (std::to_chars), so a round trip is exact.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "core/common/map_input.h"

namespace edgecarve {

void WriteMapInputHeader(std::ostream& out);
void WriteMapUpdate(const MapUpdate& update, std::ostream& out);

// Throws InputError("<where>:<line>", reason) on malformed input.
std::vector<MapUpdate> ReadMapInput(std::istream& in, const std::string& where);

}  // namespace edgecarve
