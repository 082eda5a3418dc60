// The immutable picture of the map that the core publishes for the snapshot
// and server threads: the live mesh plus the retired (frozen) surface chunks.
//
// Nothing in a MapView is ever modified after publication, so any thread
// holding a shared_ptr<const MapView> reads it without locks while the core
// goes on (the core builds a new view per update).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/common/geo.h"
#include "core/common/time.h"
#include "core/mesh/triangle_mesh.h"

namespace edgecarve {

// One frozen piece of surface. On disk once written (a binary PLY in the
// state directory); until then, or while a reader holds this entry, also in
// memory.
struct RetiredChunk {
  std::uint64_t index = 0;
  std::filesystem::path path;                // set once the file is complete
  std::shared_ptr<const TriangleMesh> mesh;  // null once only on disk
  std::uint64_t vertices = 0;
  std::uint64_t triangles = 0;
};

struct MapView {
  std::shared_ptr<const TriangleMesh> live;                  // never null
  std::vector<std::shared_ptr<const RetiredChunk>> retired;  // in retirement order
  GeoOrigin origin;
  std::string frame = "enu";  // world frame convention of the source
  TimestampNs time_ns = 0;    // sensor time of the last frame in the map
  std::uint64_t frames = 0;   // frames processed into it
  std::uint64_t version = 0;  // increases with every publication

  std::uint64_t Vertices() const;
  std::uint64_t Triangles() const;
};

}  // namespace edgecarve
