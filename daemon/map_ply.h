// Binary PLY of a whole MapView (retired chunks + live mesh), in the format
// of core/mesh/ply.h so ReadPly reads it back.
//
// WriteMapPly streams: retired chunks that are only on disk are read one at
// a time, twice (vertices, then faces), so memory stays bounded by the largest
// chunk however large the map grows. A crop (centre + radius) keeps the
// triangles whose centroid lies within the radius.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <ostream>
#include <string>

#include "core/mesh/ply.h"
#include "daemon/map_view.h"

namespace edgecarve {

struct MapCrop {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // world frame, metres
  double radius_m = 0.0;
};

// The metadata comments of a view (origin, frame, time, sequence).
PlyMetadata MapMetadata(const MapView& view, std::uint64_t sequence);

// Throws InputError when a chunk file cannot be read or the stream fails.
void WriteMapPly(const MapView& view, const PlyMetadata& metadata, std::ostream& out);

// The bytes of the map (or of its crop). nullopt when the result would
// exceed max_bytes (checked before building anything large).
std::optional<std::string> EncodeMapPly(const MapView& view, const PlyMetadata& metadata,
                                        const std::optional<MapCrop>& crop, std::int64_t max_bytes);

}  // namespace edgecarve
