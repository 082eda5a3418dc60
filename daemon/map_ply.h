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
#include <memory>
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

// The bytes of WriteMapPly, produced block by block (the server sends a
// whole-map ?MESH reply this way): at most one chunk is loaded at a time,
// so memory stays bounded by the block and the largest piece however large
// the map. Bytes() is known before the first block.
class MapPlyStream {
 public:
  MapPlyStream(std::shared_ptr<const MapView> view, const PlyMetadata& metadata);
  std::uint64_t Bytes() const { return bytes_; }
  // Appends about `budget` more bytes (at least one element) to *out; false
  // once everything was produced. Throws InputError when a chunk file cannot
  // be read.
  bool Next(std::string* out, std::size_t budget);

 private:
  // The i-th mesh: the retired chunks in order, then the live mesh.
  std::shared_ptr<const TriangleMesh> Mesh(std::size_t i) const;

  std::shared_ptr<const MapView> view_;
  std::string header_;
  std::uint64_t bytes_ = 0;
  int phase_ = 0;             // 0 header, 1 vertices, 2 faces, 3 done
  std::size_t mesh_ = 0;      // index into retired + live
  std::size_t element_ = 0;   // next vertex / face of the current mesh
  std::uint64_t offset_ = 0;  // vertices of the meshes before (phase 2)
  std::shared_ptr<const TriangleMesh> current_;
};

// The bytes of the map (or of its crop). nullopt when the result would
// exceed max_bytes (checked before building anything large).
std::optional<std::string> EncodeMapPly(const MapView& view, const PlyMetadata& metadata,
                                        const std::optional<MapCrop>& crop, std::int64_t max_bytes);

}  // namespace edgecarve
