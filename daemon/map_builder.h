// The reconstruction core as the daemon drives it: frames with their camera
// poses in, a live mesh out. The production implementation (pipeline.h)
// chains the edge-point front-end and the carving back-end; tests substitute
// their own.
// Threading: every call comes from the core thread.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <vector>

#include "core/common/image.h"
#include "core/common/map_input.h"
#include "core/common/pose.h"
#include "core/common/stats_fields.h"
#include "core/mesh/triangle_mesh.h"

namespace edgecarve {

// What one ProcessFrame did.
struct FrameWork {
  bool keyframe = false;
  std::uint64_t new_points = 0;  // points handed to the back-end by this frame
  DurationNs frontend_ns = 0;
  DurationNs backend_ns = 0;           // back-end work finished since the previous frame
  DurationNs backend_wait_ns = 0;      // time the core waited for room in the back-end queue
  std::uint64_t deferred_updates = 0;  // keyframe updates waiting for the back-end
};

// State of the map after the latest call. Listed once
// (core/common/stats_fields.h): the struct, its atomic mirror in
// CoreCounters (daemon_stats.h) and the "map" object of STATS
// (daemon_report.cc) come from this list.
#define EDGECARVE_MAP_COUNTS_FIELDS(X)                                                    \
  X(std::uint64_t, points, kState, "points in the live triangulation")                    \
  X(std::uint64_t, cells, kState, "live Delaunay cells")                                  \
  X(std::uint64_t, live_triangles, kState, "live surface triangles")                      \
  X(std::uint64_t, active_tracks, kState, "front-end tracks")                             \
  X(std::uint64_t, points_total, kState, "points ever accepted by the front-end")         \
  X(std::uint64_t, cameras_outside_o, kState,                                             \
    "live cameras whose centre is not in carved space after the last update (0 when the " \
    "carving invariant holds)")                                                           \
  X(std::uint64_t, updates_with_cameras_outside_o, kState,                                \
    "updates so far that ended with such a camera")                                       \
  X(std::uint64_t, points_removed_moving, kState,                                         \
    "points the back-end removed as moving, total (CarverOptions::moving_*)")

struct MapCounts {
  EDGECARVE_MAP_COUNTS_FIELDS(EDGECARVE_STATS_MEMBER)
};

class MapBuilder {
 public:
  virtual ~MapBuilder() = default;
  // budget_ns <= 0: unlimited (lossless). degrade_level >= 0 (see the budget
  // policy in docs/DAEMON.md). Throws InputError for a frame it rejects.
  virtual FrameWork ProcessFrame(const Frame& frame, const Rigid3d& world_from_camera,
                                 DurationNs budget_ns, int degrade_level) = 0;
  // End of the input: everything pending goes into the map.
  virtual void Finish() = 0;
  // A copy of the live surface (the caller publishes it).
  virtual std::shared_ptr<const TriangleMesh> LiveMesh() = 0;
  // The live surface together with the back-end input that carves it
  // (Carver::LiveInput), taken at the same moment; `input` is null for
  // builders that cannot hand their live state to a later run.
  struct LiveState {
    std::shared_ptr<const TriangleMesh> mesh;
    std::shared_ptr<const MapUpdate> input;
    // An earlier run's live input is still being carved: the live surface
    // is not whole yet and must not be snapshotted as this run's.
    bool carrying_on = false;
  };
  virtual LiveState Live() { return {LiveMesh(), nullptr, false}; }
  virtual MapCounts Counts() const = 0;
  // The edge-points tracked in the latest frame, in pixels (for display;
  // builders without a front-end have none).
  virtual std::vector<Eigen::Vector2f> TrackedPixels() const { return {}; }
};

}  // namespace edgecarve
