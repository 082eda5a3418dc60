// The production MapBuilder: the edge-point front-end feeding the carving
// back-end, with the daemon's budget policy on top.
//
// Budget policy (per frame, budget_ns > 0; docs/DAEMON.md "Budget"):
//  - the front-end gets budget * (1 - 0.15 * level), at least 40%; under
//    its budget it tracks fewer points and starts fewer new edge-points;
//  - the back-end runs the keyframe updates that fit the time left; at
//    degradation level L up to L updates may wait for a later, cheaper
//    frame (rays and growing deferred, never dropped);
//  - level 0 never defers; budget_ns <= 0 (lossless) runs everything at once.
// Retired surface goes to the sink given at construction.
// Threading: the core thread makes every call.
#pragma once

#include <deque>
#include <memory>

#include "core/carving/carver.h"
#include "core/common/camera.h"
#include "core/frontend/edge_point_frontend.h"
#include "core/mesh/ply.h"
#include "daemon/map_builder.h"

namespace edgecarve {

class EdgecarvePipeline final : public MapBuilder {
 public:
  // Throws std::invalid_argument for invalid options or intrinsics.
  EdgecarvePipeline(const FrontendOptions& frontend_options, const CarverOptions& carver_options,
                    const PinholeIntrinsics& intrinsics, RetiredSurfaceSink* sink);

  FrameWork ProcessFrame(const Frame& frame, const Rigid3d& world_from_camera, DurationNs budget_ns,
                         int degrade_level) override;
  void Finish() override;
  std::shared_ptr<const TriangleMesh> LiveMesh() override;
  MapCounts Counts() const override;

  std::uint64_t BackendFailures() const { return backend_failures_; }

  // Keeps every accepted point (position and mean reprojection error) for
  // AcceptedPoints(); off by default because it grows with the drive.
  void KeepAcceptedPoints(bool keep) { keep_points_ = keep; }
  const PlyPointCloud& AcceptedPoints() const { return accepted_points_; }

 private:
  // Runs one pending update; false when the back-end rejected it.
  bool RunBackend();

  EdgePointFrontend frontend_;
  Carver carver_;
  std::deque<MapUpdate> pending_;
  std::shared_ptr<const TriangleMesh> mesh_cache_;
  bool mesh_dirty_ = true;
  CarverStats last_stats_;
  std::uint64_t backend_failures_ = 0;
  bool keep_points_ = false;
  PlyPointCloud accepted_points_;
};

}  // namespace edgecarve

namespace edgecarve {

class ChunkStore;

// Hands the back-end's frozen surface to the disk-backed ChunkStore.
class ChunkStoreSink final : public RetiredSurfaceSink {
 public:
  explicit ChunkStoreSink(ChunkStore* store) : store_(store) {}
  void Append(const TriangleMesh& frozen_chunk) override;

 private:
  ChunkStore* store_;
};

}  // namespace edgecarve
