#include "daemon/core_loop.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

#include "core/common/error.h"
#include "core/common/log.h"
#include "daemon/map_storage.h"

namespace edgecarve {
namespace {

constexpr DurationNs kIdleWaitNs = 50 * kNanosPerMilli;      // loop cadence without frames
constexpr DurationNs kPoseWaitSliceNs = 5 * kNanosPerMilli;  // re-check period while waiting
// Poses per sealed trajectory block: a publication copies at most this many.
constexpr std::size_t kTrajectoryBlock = 256;

}  // namespace

CoreLoop::CoreLoop(const DaemonOptions& options, CoreInputs inputs, MapBuilder* builder,
                   ChunkStore* chunks)
    : options_(options),
      inputs_(std::move(inputs)),
      builder_(builder),
      chunks_(chunks),
      budget_(options_.budget, inputs_.budget_policy) {
  const auto gap = static_cast<DurationNs>(options_.sources.max_pose_gap_ms * kNanosPerMilli);
  tracks_.assign(inputs_.poses.size(), PoseTrack(gap));
  // What the builder holds already (a map carried on from an earlier run)
  // is in the first view, so the first snapshot can name it.
  auto view = std::make_shared<MapView>();
  const MapBuilder::LiveState live = builder_->Live();
  view->live = live.mesh ? live.mesh : std::make_shared<const TriangleMesh>();
  view->live_input = live.input;
  view->carrying_on = live.carrying_on;
  if (chunks_ != nullptr) {
    view->retired = chunks_->ChunksForView(0);
    view->next_chunk = chunks_->NextIndex();
  }
  view->origin = inputs_.origin;
  view->frame = inputs_.frame_convention;
  view_ = view;
}

CoreLoop::~CoreLoop() {
  RequestStop();
  Join();
}

void CoreLoop::Start() {
  thread_ = std::thread([this] { Run(); });
}

void CoreLoop::RequestStop() { stop_.store(true, std::memory_order_release); }

void CoreLoop::Join() {
  if (thread_.joinable()) thread_.join();
}

std::shared_ptr<const MapView> CoreLoop::View() const {
  std::lock_guard<std::mutex> lock(view_mutex_);
  return view_;
}

void CoreLoop::Run() {
  while (!stop_.load(std::memory_order_acquire)) {
    const std::int64_t stall_after = options_.debug.stall_core_after_frames;
    if (stall_after > 0 && counters_.frames_taken.load(std::memory_order_relaxed) >=
                               static_cast<std::uint64_t>(stall_after)) {
      // Test hook: no progress (no heartbeat), but still stoppable.
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      continue;
    }
    counters_.heartbeat.fetch_add(1, std::memory_order_relaxed);
    const Frame* frame = inputs_.frames->Take(kIdleWaitNs);
    if (frame == nullptr) {
      if (inputs_.frames->Drained()) break;
      MaybePublish();
      continue;
    }
    counters_.frames_taken.fetch_add(1, std::memory_order_relaxed);
    ProcessOne(*frame);
    inputs_.frames->Release();
  }
  // End of input or stop: the rest of the work goes into the map.
  try {
    builder_->Finish();
  } catch (const std::exception& e) {
    EC_LOG(kError, "core") << "finishing the map failed: " << e.what();
  }
  UpdateCounts();
  Publish();
  counters_.finished.store(true, std::memory_order_release);
}

bool CoreLoop::LookupPose(TimestampNs t, Rigid3d* world_from_vehicle) {
  const TimestampNs start = MonotonicNowNs();
  const auto wait_ns = static_cast<DurationNs>(options_.sources.pose_wait_ms * kNanosPerMilli);
  while (true) {
    bool waiting_helps = false;
    for (std::size_t i = 0; i < tracks_.size(); ++i) {
      PoseQueue& queue = *inputs_.poses[i];
      tracks_[i].FeedUntil(queue, t);
      const PoseLookup result = tracks_[i].Lookup(t, world_from_vehicle);
      if (result == PoseLookup::kOk) {
        counters_.pose_wait.Add(MonotonicNowNs() - start);
        return true;
      }
      // Only a source that may still deliver a later sample is worth waiting for.
      if (result == PoseLookup::kNeedLater && !(queue.Closed() && queue.Depth() == 0)) {
        waiting_helps = true;
      }
    }
    const DurationNs waited = MonotonicNowNs() - start;
    if (!waiting_helps || stop_.load(std::memory_order_acquire) ||
        (!inputs_.lossless && waited >= wait_ns)) {
      break;
    }
    const DurationNs slice =
        inputs_.lossless ? kPoseWaitSliceNs : std::min(kPoseWaitSliceNs, wait_ns - waited);
    WakeSignal& signal = inputs_.poses.front()->DataSignal();
    signal.WaitFor(signal.Sequence(), slice);
    counters_.heartbeat.fetch_add(1, std::memory_order_relaxed);
  }
  counters_.pose_wait.Add(MonotonicNowNs() - start);
  return false;
}

void CoreLoop::ProcessOne(const Frame& frame) {
  const TimestampNs start = MonotonicNowNs();
  Rigid3d world_from_vehicle;
  const bool have_pose = LookupPose(frame.time_ns, &world_from_vehicle);
  std::uint64_t rejected = 0;
  for (auto& track : tracks_) {
    track.TrimBefore(frame.time_ns);
    rejected += track.Rejected();
  }
  counters_.poses_rejected.store(rejected, std::memory_order_relaxed);
  if (!have_pose) {
    counters_.frames_no_pose.fetch_add(1, std::memory_order_relaxed);
    EC_LOG(kDebug, "core") << "frame " << frame.sequence << " dropped: no pose at its time";
    return;
  }
  if (!inputs_.origin.valid) AdoptOrigin();

  const Rigid3d world_from_camera = world_from_vehicle * inputs_.vehicle_from_camera;
  const DurationNs budget_ns = budget_.BeginFrame(frame.time_ns, inputs_.lossless);
  counters_.budget_ns.store(budget_ns, std::memory_order_relaxed);

  FrameWork work;
  try {
    work = builder_->ProcessFrame(frame, world_from_camera, budget_ns, budget_.level());
  } catch (const InputError& e) {
    counters_.frames_rejected.fetch_add(1, std::memory_order_relaxed);
    EC_LOG(kWarning, "core") << "frame " << frame.sequence << " rejected: " << e.what();
    return;
  }
  // The frame was processed: the recording gets it with the pose it used.
  if (inputs_.recorder != nullptr) inputs_.recorder->Offer(frame, world_from_vehicle);
  counters_.frames_processed.fetch_add(1, std::memory_order_relaxed);
  // The picture for viewers: one copy of the image per view period at most
  // (a KITTI frame is 466 kB, a copy well under a millisecond).
  const DurationNs view_period_ns =
      static_cast<DurationNs>(options_.snapshots.view_period_s * kNanosPerSecond);
  if (MonotonicNowNs() - picture_taken_ns_ >= view_period_ns) {
    auto picture = std::make_shared<CameraPicture>();
    picture->time_ns = frame.time_ns;
    picture->sequence = frame.sequence;
    picture->image = frame.image;
    picture->edge_points = builder_->TrackedPixels();
    picture_ = std::move(picture);
    picture_taken_ns_ = MonotonicNowNs();
  }
  have_camera_ = true;
  camera_.time_ns = frame.time_ns;
  camera_.position_in_world = world_from_camera.translation();
  camera_.world_from_camera_rotation = Eigen::Quaterniond(world_from_camera.rotation());
  if (counters_.first_frame_time_ns.load(std::memory_order_relaxed) == 0) {
    counters_.first_frame_time_ns.store(frame.time_ns, std::memory_order_relaxed);
  }
  counters_.last_frame_time_ns.store(frame.time_ns, std::memory_order_relaxed);
  if (work.keyframe) counters_.keyframes.fetch_add(1, std::memory_order_relaxed);
  counters_.frontend.Add(work.frontend_ns);
  counters_.backend.Add(work.backend_ns);
  counters_.deferred_updates.store(work.deferred_updates, std::memory_order_relaxed);
  UpdateCounts();

  MaybePublish();
  const DurationNs elapsed = MonotonicNowNs() - start;
  counters_.frame_total.Add(elapsed);

  // Degradation steps: see docs/DAEMON.md ("Budget").
  if (budget_ns > 0) {
    const BudgetController::Outcome outcome = budget_.EndFrame(elapsed, budget_ns);
    if (outcome.overrun) counters_.budget_overruns.fetch_add(1, std::memory_order_relaxed);
    if (outcome.change == BudgetController::Change::kDegraded) {
      EC_LOG(kInfo, "core") << "over budget: degradation level " << budget_.level();
    } else if (outcome.change == BudgetController::Change::kRecovered) {
      EC_LOG(kInfo, "core") << "within budget: degradation level " << budget_.level();
    }
    counters_.degrade_level.store(budget_.level(), std::memory_order_relaxed);
  }
}

void CoreLoop::AdoptOrigin() {
  if (inputs_.origin_source == nullptr) return;
  const std::optional<GeoOrigin> origin = inputs_.origin_source->Origin();
  if (!origin || !origin->valid) return;
  inputs_.origin = *origin;
  if (inputs_.recorder != nullptr) inputs_.recorder->SetOrigin(*origin);
  MapStorage* storage = chunks_ != nullptr ? chunks_->Storage() : nullptr;
  if (storage == nullptr) return;
  try {
    storage->SetOrigin(*origin);
  } catch (const InputError& e) {
    // The map goes on in this frame; a restart without the record would
    // anchor elsewhere, so say so loudly.
    EC_LOG(kError, "core") << "the map's origin could not be persisted: " << e.what();
  }
}

void CoreLoop::UpdateCounts() {
  const MapCounts from = builder_->Counts();
  CoreCounters* to = &counters_;
  EDGECARVE_MAP_COUNTS_FIELDS(EDGECARVE_STATS_STORE)
}

void CoreLoop::MaybePublish() {
  const bool requested = view_requested_.load(std::memory_order_relaxed);
  const bool changed =
      counters_.frames_processed.load(std::memory_order_relaxed) != published_frames_;
  const bool due = MonotonicNowNs() - last_publish_ns_ >
                   static_cast<DurationNs>(options_.snapshots.view_period_s * kNanosPerSecond);
  if (requested || (changed && due)) Publish();
}

void CoreLoop::Publish() {
  const TimestampNs start = MonotonicNowNs();
  view_requested_.store(false, std::memory_order_relaxed);
  auto view = std::make_shared<MapView>();
  const MapBuilder::LiveState live = builder_->Live();
  view->live = live.mesh ? live.mesh : std::make_shared<const TriangleMesh>();
  view->live_input = live.input;
  view->carrying_on = live.carrying_on;
  view->version = ++version_;
  if (chunks_ != nullptr) {
    view->retired = chunks_->ChunksForView(view->version);
    view->next_chunk = chunks_->NextIndex();
  }
  view->origin = inputs_.origin;
  view->frame = inputs_.frame_convention;
  view->time_ns = counters_.last_frame_time_ns.load(std::memory_order_relaxed);
  view->frames = counters_.frames_processed.load(std::memory_order_relaxed);
  published_frames_ = view->frames;
  if (have_camera_) {
    camera_.version = view->version;
    if (camera_.time_ns != trajectory_last_ns_) {  // one pose per view with a new frame
      trajectory_open_.push_back(camera_);
      trajectory_last_ns_ = camera_.time_ns;
      if (trajectory_open_.size() == kTrajectoryBlock) {
        trajectory_sealed_.push_back(
            std::make_shared<const std::vector<CameraPose>>(std::move(trajectory_open_)));
        trajectory_open_.clear();
      }
    }
    view->has_camera = true;
    view->camera =
        trajectory_open_.empty() ? trajectory_sealed_.back()->back() : trajectory_open_.back();
  }
  view->picture = picture_;
  view->trajectory = trajectory_sealed_;
  if (!trajectory_open_.empty()) {
    view->trajectory.push_back(std::make_shared<const std::vector<CameraPose>>(trajectory_open_));
  }
  {
    std::lock_guard<std::mutex> lock(view_mutex_);
    view->live_version = view_ && view_->live == view->live ? view_->live_version : view->version;
    view_ = std::move(view);
  }
  last_publish_ns_ = MonotonicNowNs();
  counters_.views_published.fetch_add(1, std::memory_order_relaxed);
  counters_.publish.Add(last_publish_ns_ - start);
}

}  // namespace edgecarve
