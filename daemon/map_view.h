// The immutable picture of the map that the core publishes for the snapshot
// and server threads: the live mesh plus the retired (frozen) surface chunks.
//
// Nothing in a MapView is ever modified after publication, so any thread
// holding a shared_ptr<const MapView> reads it without locks while the core
// goes on (the core builds a new view per update).
#pragma once

#include <Eigen/Geometry>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/common/geo.h"
#include "core/common/image.h"
#include "core/common/map_input.h"
#include "core/common/time.h"
#include "core/mesh/triangle_mesh.h"

namespace edgecarve {

// One frozen piece of surface. Retired by the back-end, it is held in
// memory (one entry per chunk) until the snapshot thread has stored it; then
// it is replaced by one entry per tile piece, only on disk (a binary PLY in
// the state directory, named by the journal), which is also what earlier runs
// of the map contribute.
struct RetiredChunk {
  std::uint64_t index = 0;  // chunk number within its run
  std::uint64_t run = 0;    // the run that retired (wrote) the chunk
  // Version of the first view that holds this surface (the pieces of a
  // written chunk keep the chunk's): frozen surface "added since version V"
  // is what has first_version > V (?CHANGES, daemon/changes.h).
  std::uint64_t first_version = 0;
  std::filesystem::path path;                // set once the file is durable
  std::shared_ptr<const TriangleMesh> mesh;  // null once only on disk
  std::uint64_t vertices = 0;
  std::uint64_t triangles = 0;
  // The tile (horizontal square of tile_m, see daemon/state/map_state.h)
  // every triangle's centroid lies in, for pieces on disk; lets a crop skip
  // the files of tiles far from its centre.
  bool has_tile = false;
  std::int32_t tile_x = 0, tile_y = 0;
  double tile_m = 0.0;
  bool tile_xz = false;  // the tile's second axis is z (kitti_odometry frame)
};

// The camera pose of the newest frame of a published view.
struct CameraPose {
  std::uint64_t version = 0;  // the view that first published it
  TimestampNs time_ns = 0;    // the frame's time
  Eigen::Vector3d position_in_world = Eigen::Vector3d::Zero();
  Eigen::Quaterniond world_from_camera_rotation = Eigen::Quaterniond::Identity();
};

// The trajectory as immutable blocks of poses, oldest first: a view copies
// the block pointers and only the last, partial block, so publishing stays
// cheap however long the drive.
using TrajectoryBlocks = std::vector<std::shared_ptr<const std::vector<CameraPose>>>;

// The newest camera image the core kept for display, with the edge-points
// tracked in it; copied at most once per view_period_s (daemon/core_loop.cc).
struct CameraPicture {
  TimestampNs time_ns = 0;
  std::uint64_t sequence = 0;
  GrayImage image;
  std::vector<Eigen::Vector2f> edge_points;  // pixels
};

struct MapView {
  std::shared_ptr<const TriangleMesh> live;  // never null
  // The back-end input that carves `live` (MapBuilder::Live), kept with each
  // live snapshot so a restart goes on from it; null when the builder has none.
  std::shared_ptr<const MapUpdate> live_input;
  // The back-end is still carving an earlier run's live input
  // (MapBuilder::LiveState): no snapshot is written of this view.
  bool carrying_on = false;
  std::vector<std::shared_ptr<const RetiredChunk>> retired;  // in retirement order
  GeoOrigin origin;
  std::string frame = "enu";       // world frame convention of the source
  TimestampNs time_ns = 0;         // sensor time of the last frame in the map
  std::uint64_t frames = 0;        // frames processed into it
  std::uint64_t version = 0;       // increases with every publication
  std::uint64_t live_version = 0;  // the version at which `live` last changed
  bool has_camera = false;         // `camera` holds the newest frame's pose
  CameraPose camera;
  TrajectoryBlocks trajectory;                   // one pose per view that had a new frame
  std::shared_ptr<const CameraPicture> picture;  // null until a frame was processed
  // This run's chunks numbered below this are in `retired`, not in `live`.
  std::uint64_t next_chunk = 0;

  std::uint64_t Vertices() const;
  std::uint64_t Triangles() const;
};

}  // namespace edgecarve
