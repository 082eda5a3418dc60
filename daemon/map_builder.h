// The reconstruction core as the daemon drives it: frames with their camera
// poses in, a live mesh out. The production implementation (pipeline.h)
// chains the edge-point front-end and the carving back-end; tests substitute
// their own.
// Threading: every call comes from the core thread.
#pragma once

#include <cstdint>
#include <memory>

#include "core/common/image.h"
#include "core/common/pose.h"
#include "core/mesh/triangle_mesh.h"

namespace edgecarve {

// What one ProcessFrame did.
struct FrameWork {
  bool keyframe = false;
  std::uint64_t new_points = 0;  // points handed to the back-end by this frame
  DurationNs frontend_ns = 0;
  DurationNs backend_ns = 0;       // back-end work finished since the previous frame
  DurationNs backend_wait_ns = 0;  // time the core waited for room in the back-end queue
  std::uint64_t deferred_updates = 0;  // keyframe updates waiting for the back-end
};

// State of the map after the latest call.
struct MapCounts {
  std::uint64_t points = 0;          // points in the live triangulation
  std::uint64_t cells = 0;           // live Delaunay cells
  std::uint64_t live_triangles = 0;  // live surface triangles
  std::uint64_t active_tracks = 0;   // front-end tracks
  std::uint64_t points_total = 0;    // points ever accepted by the front-end
  // Live cameras whose centre is not in carved space after the last update,
  // and how many updates so far ended with such a camera (both 0 when the
  // carving invariant holds).
  std::uint64_t cameras_outside_o = 0;
  std::uint64_t updates_with_cameras_outside_o = 0;
  std::uint64_t points_removed_moving = 0;  // by the back-end, total (moving points)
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
  virtual MapCounts Counts() const = 0;
};

}  // namespace edgecarve
