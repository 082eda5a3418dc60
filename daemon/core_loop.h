// The core thread: takes frames from the camera queue, finds each frame's
// camera pose by interpolating the pose sources at its time, runs the
// MapBuilder under the per-frame budget and publishes immutable MapViews.
//
// Pose lookup: sources are in priority order; the first whose samples
// bracket the frame time (within max_pose_gap_ms) gives world_from_vehicle,
// and world_from_camera = world_from_vehicle * vehicle_from_camera. When no
// source has a sample at or after the frame time yet, the frame waits up to
// pose_wait_ms (lossless replay: until the pose sources end); a frame
// without a pose then is dropped and counted.
//
// Recording: with a Recorder, every processed frame is offered to it with
// the world_from_vehicle used (Offer never waits; daemon/recorder.h).
// Budget policy: BudgetController (daemon/budget.h).
// Threading: the core thread runs Run(); View()/RequestView()/Counters()
// from any thread; RequestStop from any thread.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "daemon/budget.h"
#include "daemon/chunk_store.h"
#include "daemon/daemon_stats.h"
#include "daemon/frame_queue.h"
#include "daemon/map_builder.h"
#include "daemon/map_view.h"
#include "daemon/options.h"
#include "daemon/pose_queue.h"
#include "daemon/pose_track.h"
#include "daemon/recorder.h"
#include "drivers/interface/pose_source.h"

namespace edgecarve {

struct CoreInputs {
  FrameQueue* frames = nullptr;
  std::vector<PoseQueue*> poses;  // priority order
  Rigid3d vehicle_from_camera = Rigid3d::Identity();
  GeoOrigin origin;  // stamped on every view
  // Live sources without a configured origin: `origin` is invalid until the
  // first pose, then taken from this source (its first fix) and persisted
  // in the map's journal (through the chunk store's MapStorage).
  const PoseSource* origin_source = nullptr;
  std::string frame_convention = "enu";
  bool lossless = false;
  BudgetPolicyOptions budget_policy;  // the map builder must be given the same
  Recorder* recorder = nullptr;       // null: no recording
};

class CoreLoop {
 public:
  CoreLoop(const DaemonOptions& options, CoreInputs inputs, MapBuilder* builder,
           ChunkStore* chunks);
  ~CoreLoop();
  CoreLoop(const CoreLoop&) = delete;
  CoreLoop& operator=(const CoreLoop&) = delete;

  void Start();
  // The current frame is finished, pending work goes into the map, a last
  // view is published, then the thread ends.
  void RequestStop();
  void Join();

  std::shared_ptr<const MapView> View() const;
  void RequestView() { view_requested_.store(true, std::memory_order_relaxed); }
  const CoreCounters& Counters() const { return counters_; }
  CoreCounters& MutableCounters() { return counters_; }

  // Runs the loop on the calling thread (Start() does it on a new thread).
  void Run();

 private:
  bool LookupPose(TimestampNs t, Rigid3d* world_from_vehicle);
  void ProcessOne(const Frame& frame);
  void AdoptOrigin();
  void MaybePublish();
  void Publish();
  void UpdateCounts();

  DaemonOptions options_;
  CoreInputs inputs_;
  MapBuilder* builder_;
  ChunkStore* chunks_;
  std::vector<PoseTrack> tracks_;
  CoreCounters counters_;

  BudgetController budget_;  // core thread only

  std::atomic<bool> stop_{false};
  std::atomic<bool> view_requested_{true};
  TimestampNs last_publish_ns_ = 0;
  std::uint64_t version_ = 0;
  std::uint64_t published_frames_ = 0;
  // Core thread only: the newest processed frame's pose and the trajectory
  // (sealed blocks + the open one) that views carry (daemon/map_view.h).
  bool have_camera_ = false;
  CameraPose camera_;
  TimestampNs trajectory_last_ns_ = 0;
  TrajectoryBlocks trajectory_sealed_;
  std::vector<CameraPose> trajectory_open_;
  std::shared_ptr<const CameraPicture> picture_;
  TimestampNs picture_taken_ns_ = 0;  // monotonic
  mutable std::mutex view_mutex_;
  std::shared_ptr<const MapView> view_;
  std::thread thread_;
};

}  // namespace edgecarve
