#include "daemon/pipeline.h"

#include <algorithm>
#include <exception>
#include <stdexcept>
#include <unordered_map>

#include "core/common/error.h"
#include "core/common/log.h"

namespace edgecarve {
namespace {

// Runs as the first member is initialised, so a bad policy throws before the
// back-end thread (the last member) exists; the constructor body must not.
const BudgetPolicyOptions& Checked(const BudgetPolicyOptions& policy) {
  policy.Check();
  return policy;
}

}  // namespace

EdgecarvePipeline::EdgecarvePipeline(const FrontendOptions& frontend_options,
                                     const CarverOptions& carver_options,
                                     const PinholeIntrinsics& intrinsics, RetiredSurfaceSink* sink,
                                     const BudgetPolicyOptions& budget_policy)
    : budget_policy_(Checked(budget_policy)),
      frontend_(frontend_options, intrinsics),
      carver_(carver_options, sink),
      mesh_(std::make_shared<const TriangleMesh>()),
      backend_([this] { BackendLoop(); }) {}

EdgecarvePipeline::~EdgecarvePipeline() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  work_ready_.notify_all();
  backend_.join();
}

void EdgecarvePipeline::BackendLoop() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (true) {
    work_ready_.wait(lock, [this] { return stop_ || !waiting_.empty() || !carried_.empty(); });
    if (waiting_.empty() && carried_.empty()) return;  // stop_: Finish() drains first
    const bool carried = !carried_.empty();
    std::deque<MapUpdate>& from = carried ? carried_ : waiting_;
    MapUpdate update = std::move(from.front());
    from.pop_front();
    busy_ = true;
    lock.unlock();

    const TimestampNs start = MonotonicNowNs();
    bool failed = false;
    CarverStats stats;
    std::shared_ptr<TriangleMesh> mesh;
    std::shared_ptr<MapUpdate> input;
    try {
      stats = carver_.Update(update);
      // The live mesh is extracted when the back-end has caught up, or when
      // the published one is older than mesh_refresh_ns: while updates wait,
      // extracting after each would only put the back-end further behind.
      bool extract = false;
      {
        std::lock_guard<std::mutex> guard(mutex_);
        // The last carried-on update always: the first view that is no
        // longer carrying on must hold all of it.
        extract = (waiting_.empty() && carried_.empty()) || (carried && carried_.empty()) ||
                  start - last_extract_ns_ >= budget_policy_.mesh_refresh_ns;
      }
      if (extract) {
        mesh = std::make_shared<TriangleMesh>();
        carver_.ExtractLiveMesh(mesh.get());
        // With the mesh, what carves it: a snapshot keeps both, so that a
        // restart can go on with this surface (MapBuilder::Live).
        input = std::make_shared<MapUpdate>(carver_.LiveInput());
        last_extract_ns_ = MonotonicNowNs();
      }
    } catch (const InputError& e) {
      failed = true;
      EC_LOG(kWarning, "core") << "back-end rejected an update: " << e.what();
    } catch (const std::exception& e) {  // e.g. bad_alloc: keep mapping with what is there
      failed = true;
      EC_LOG(kError, "core") << "back-end update failed: " << e.what();
    }
    const DurationNs spent = MonotonicNowNs() - start;

    lock.lock();
    busy_ = false;
    backend_time_ns_ += spent;
    if (failed) {
      ++backend_failures_;
    } else {
      last_stats_ = stats;
      points_removed_moving_ += stats.points_removed_moving;
      if (stats.cameras_outside_o > 0) {
        ++updates_with_cameras_outside_o_;
        EC_LOG(kWarning, "core") << stats.cameras_outside_o
                                 << " live camera(s) outside carved space after a back-end update";
      }
      if (mesh) {
        mesh_ = std::move(mesh);
        input_ = std::move(input);
      }
    }
    if (carried) {
      carried_points_ += stats.points_inserted;
      if (carried_.empty()) {
        carrying_on_ = false;
        EC_LOG(kInfo, "core") << "carried on the earlier run's live surface: " << carried_points_
                              << " points, " << stats.surface_triangles << " live triangles, in "
                              << NanosToMillis(MonotonicNowNs() - carry_on_start_ns_) << " ms";
      }
    }
    work_done_.notify_all();
  }
}

DurationNs EdgecarvePipeline::WaitForRoom(std::size_t max_waiting) {
  const TimestampNs start = MonotonicNowNs();
  std::unique_lock<std::mutex> lock(mutex_);
  work_done_.wait(lock, [&] { return waiting_.size() <= max_waiting; });
  return MonotonicNowNs() - start;
}

DurationNs EdgecarvePipeline::TakeBackendTime() {
  std::lock_guard<std::mutex> lock(mutex_);
  const DurationNs t = backend_time_ns_;
  backend_time_ns_ = 0;
  return t;
}

FrameWork EdgecarvePipeline::ProcessFrame(const Frame& frame, const Rigid3d& world_from_camera,
                                          DurationNs budget_ns, int degrade_level) {
  FrameWork work;
  const TimestampNs start = MonotonicNowNs();
  const DurationNs frontend_budget = FrontendBudgetNs(budget_policy_, budget_ns, degrade_level);
  FrontendResult result = frontend_.ProcessFrame(frame, world_from_camera, frontend_budget);
  work.frontend_ns = MonotonicNowNs() - start;
  const std::size_t max_waiting = MaxWaitingUpdates(budget_policy_, budget_ns, degrade_level);
  if (result.update) {
    work.keyframe = true;
    work.new_points = result.update->points.size();
    if (keep_points_) {
      if (accepted_points_.scalars.empty()) {
        accepted_points_.scalars.push_back({"reprojection_error_px", {}});
      }
      auto& errors = accepted_points_.scalars.front().second;
      for (const MapPoint& point : result.update->points) {
        accepted_points_.points.push_back(point.point_in_world);
        errors.push_back(point.mean_reprojection_error_px);
      }
    }
    ShiftIds(&*result.update);
    // Room for this update first: the core waits rather than let the queue
    // grow. Not while an earlier run's input is carved at start: the frames
    // of that moment are tracked and queued (as many as it takes, a few
    // keyframes) instead of dropped.
    if (!CarryingOn()) work.backend_wait_ns = WaitForRoom(max_waiting - 1);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      waiting_.push_back(std::move(*result.update));
      work.deferred_updates = waiting_.size();
    }
    work_ready_.notify_one();
  } else {
    std::lock_guard<std::mutex> lock(mutex_);
    work.deferred_updates = waiting_.size();
  }
  work.backend_ns = TakeBackendTime();
  return work;
}

void EdgecarvePipeline::Finish() {
  MapUpdate rest = frontend_.Finish();
  ShiftIds(&rest);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!rest.cameras.empty() || !rest.points.empty()) waiting_.push_back(std::move(rest));
  }
  work_ready_.notify_one();
  std::unique_lock<std::mutex> lock(mutex_);
  work_done_.wait(lock, [this] { return waiting_.empty() && carried_.empty() && !busy_; });
}

std::shared_ptr<const TriangleMesh> EdgecarvePipeline::LiveMesh() {
  std::lock_guard<std::mutex> lock(mutex_);
  return mesh_;
}

MapBuilder::LiveState EdgecarvePipeline::Live() {
  std::lock_guard<std::mutex> lock(mutex_);
  return {mesh_, input_, carrying_on_};
}

bool EdgecarvePipeline::CarryingOn() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return carrying_on_;
}

void EdgecarvePipeline::ShiftIds(MapUpdate* update) const {
  if (camera_id_offset_ == 0 && point_id_offset_ == 0) return;
  for (MapCamera& camera : update->cameras) camera.id += camera_id_offset_;
  for (MapPoint& point : update->points) {
    point.id += point_id_offset_;
    for (CameraId& id : point.seen_by) id += camera_id_offset_;
  }
}

void EdgecarvePipeline::CarryOn(MapUpdate input) {
  // Dense ids from 0, in the input's order (ascending), so they stay small
  // however many restarts a map sees.
  std::unordered_map<CameraId, CameraId> camera_ids;
  for (MapCamera& camera : input.cameras) {
    const CameraId id = camera_ids.size();
    camera_ids.emplace(camera.id, id);
    camera.id = id;
  }
  PointId next_point = 0;
  for (MapPoint& point : input.points) {
    point.id = next_point++;
    std::vector<CameraId> known;
    for (CameraId id : point.seen_by) {
      const auto it = camera_ids.find(id);
      if (it != camera_ids.end()) known.push_back(it->second);
    }
    std::sort(known.begin(), known.end());
    point.seen_by = std::move(known);
  }
  camera_id_offset_ = camera_ids.size();
  point_id_offset_ = next_point;
  std::vector<MapUpdate> updates = Carver::InCameraOrder(std::move(input));
  std::lock_guard<std::mutex> lock(mutex_);
  carry_on_start_ns_ = MonotonicNowNs();
  for (MapUpdate& update : updates) carried_.push_back(std::move(update));
  carrying_on_ = !carried_.empty();
  work_ready_.notify_one();
}

MapCounts EdgecarvePipeline::Counts() const {
  MapCounts counts;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    counts.points = last_stats_.vertices;
    counts.cells = last_stats_.cells;
    counts.live_triangles = mesh_->triangles.size();
    counts.cameras_outside_o = last_stats_.cameras_outside_o;
    counts.updates_with_cameras_outside_o = updates_with_cameras_outside_o_;
    counts.points_removed_moving = points_removed_moving_;
  }
  counts.active_tracks = static_cast<std::uint64_t>(frontend_.ActiveTracks());
  counts.points_total = static_cast<std::uint64_t>(frontend_.Totals().accepted);
  return counts;
}

std::uint64_t EdgecarvePipeline::BackendFailures() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return backend_failures_;
}

}  // namespace edgecarve

#include "daemon/chunk_store.h"

namespace edgecarve {

void ChunkStoreSink::Append(const TriangleMesh& frozen_chunk) { store_->Append(frozen_chunk); }

}  // namespace edgecarve
