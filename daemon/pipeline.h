// The production MapBuilder: the edge-point front-end feeding the carving
// back-end, with the daemon's budget policy on top.
//
// The back-end runs on its own thread, so on a 2-core vehicle computer the
// carving of one keyframe overlaps the tracking of the next frames.
//
// Budget policy: BudgetController (daemon/budget.h) sets the level; here,
// per frame, the front-end gets FrontendBudgetNs of the budget (under it, it
// tracks fewer points and starts fewer new edge-points), and keyframe
// updates wait for the back-end in a queue of MaxWaitingUpdates (rays and
// growing deferred, never dropped); a further update makes the core thread
// wait for room, which shows as an overrun and raises the level.
// Retired surface goes to the sink given at construction, from the back-end
// thread (ChunkStore::Append is thread-safe). The live mesh is re-extracted
// when the back-end has caught up, at least every
// BudgetPolicyOptions::mesh_refresh_ns otherwise.
// Threading: the core thread makes every call; the carver and the sink are
// used only by the back-end thread; everything they share is under mutex_.
#pragma once

#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <thread>

#include "core/carving/carver.h"
#include "core/common/camera.h"
#include "core/frontend/edge_point_frontend.h"
#include "core/mesh/ply.h"
#include "daemon/budget.h"
#include "daemon/map_builder.h"

namespace edgecarve {

class EdgecarvePipeline final : public MapBuilder {
 public:
  // Throws std::invalid_argument for invalid options or intrinsics.
  EdgecarvePipeline(const FrontendOptions& frontend_options, const CarverOptions& carver_options,
                    const PinholeIntrinsics& intrinsics, RetiredSurfaceSink* sink,
                    const BudgetPolicyOptions& budget_policy = BudgetPolicyOptions());
  ~EdgecarvePipeline() override;
  EdgecarvePipeline(const EdgecarvePipeline&) = delete;
  EdgecarvePipeline& operator=(const EdgecarvePipeline&) = delete;

  FrameWork ProcessFrame(const Frame& frame, const Rigid3d& world_from_camera, DurationNs budget_ns,
                         int degrade_level) override;
  void Finish() override;
  std::shared_ptr<const TriangleMesh> LiveMesh() override;
  LiveState Live() override;

  // Before the first frame: the live input an earlier run left
  // (Carver::LiveInput, kept with its last live snapshot) is carved first,
  // camera by camera (Carver::InCameraOrder), so the map goes on from that
  // surface instead of building a second one over it. Its cameras and
  // points are renumbered from 0 and this run's front-end ids are shifted
  // above them. Does not wait: the front-end tracks the first frames
  // meanwhile, its updates wait behind (not counted against the budget's
  // queue), and Live() says `carrying_on` until the last one is carved.
  void CarryOn(MapUpdate input);
  MapCounts Counts() const override;
  std::vector<Eigen::Vector2f> TrackedPixels() const override { return frontend_.TrackedPixels(); }

  std::uint64_t BackendFailures() const;

  // Keeps every accepted point (position and mean reprojection error) for
  // AcceptedPoints(); off by default because it grows with the drive.
  void KeepAcceptedPoints(bool keep) { keep_points_ = keep; }
  const PlyPointCloud& AcceptedPoints() const { return accepted_points_; }

 private:
  void BackendLoop();
  // Blocks until at most `max_waiting` updates wait; returns the time waited.
  DurationNs WaitForRoom(std::size_t max_waiting);
  bool CarryingOn() const;
  // This run's ids shifted above the carried-on input's (CarryOn).
  void ShiftIds(MapUpdate* update) const;
  // Back-end time spent since the last call (updates and mesh extraction).
  DurationNs TakeBackendTime();

  BudgetPolicyOptions budget_policy_;
  EdgePointFrontend frontend_;
  Carver carver_;  // back-end thread only
  // Added to the front-end's camera and point ids (core thread; set by
  // CarryOn before any frame): the carried-on input holds the ids below.
  std::uint64_t camera_id_offset_ = 0;
  std::uint64_t point_id_offset_ = 0;
  bool keep_points_ = false;
  PlyPointCloud accepted_points_;  // core thread only

  mutable std::mutex mutex_;
  std::condition_variable work_ready_;  // an update was queued, or stop_
  std::condition_variable work_done_;   // an update was finished
  std::deque<MapUpdate> waiting_;
  std::deque<MapUpdate> carried_;  // CarryOn's updates, carved before waiting_
  bool carrying_on_ = false;       // until the last of carried_ is carved
  TimestampNs carry_on_start_ns_ = 0;
  std::uint64_t carried_points_ = 0;  // inserted from carried_ so far
  bool busy_ = false;                 // the back-end is running an update
  bool stop_ = false;
  std::shared_ptr<const TriangleMesh> mesh_;
  std::shared_ptr<const MapUpdate> input_;  // extracted with mesh_
  CarverStats last_stats_;
  std::uint64_t backend_failures_ = 0;
  std::uint64_t updates_with_cameras_outside_o_ = 0;
  std::uint64_t points_removed_moving_ = 0;
  DurationNs backend_time_ns_ = 0;   // since the last TakeBackendTime()
  TimestampNs last_extract_ns_ = 0;  // back-end thread only
  std::thread backend_;              // last: started once everything above exists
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
