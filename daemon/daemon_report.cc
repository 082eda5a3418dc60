// STATUS/STATS objects, the STATUS= line, progress output and the summary.
#include <unistd.h>

#include <cstdio>

#include "core/common/log.h"
#include "daemon/daemon_impl.h"

namespace edgecarve {
namespace {

nlohmann::json TimerJson(const StageTimer& t) {
  return {{"count", t.count.load()},
          {"mean_ms", t.MeanMs()},
          {"max_ms", NanosToMillis(t.max_ns.load())},
          {"last_ms", NanosToMillis(t.last_ns.load())}};
}

double SensorSeconds(const CoreCounters& c) {
  const TimestampNs first = c.first_frame_time_ns.load();
  const TimestampNs last = c.last_frame_time_ns.load();
  return first == 0 ? 0.0 : NanosToSeconds(last - first);
}

}  // namespace

nlohmann::json DaemonImpl::DiskJson() const {
  nlohmann::json disk = storage_->DiskStatus();
  disk["chunks_written"] = chunks_->ChunksWritten();
  disk["chunk_write_failures"] = chunks_->WriteFailures();
  disk["frozen_triangles_at_start"] = storage_->FrozenTriangles();
  return disk;
}

nlohmann::json DaemonImpl::RecordJson() const {
  if (!recorder_) return {{"state", "off"}};
  return recorder_->Json();
}

nlohmann::json DaemonImpl::Status() const {
  const CoreCounters& c = core_->Counters();
  const std::shared_ptr<const MapView> view = core_->View();
  nlohmann::json status = {{"class", "STATUS"},
                           {"release", EDGECARVE_VERSION},
                           {"state", state_.load()},
                           {"uptime_s", NanosToSeconds(MonotonicNowNs() - start_ns_)},
                           {"source", drive_label_},
                           {"rate", drive_rate_},
                           {"frames_processed", c.frames_processed.load()},
                           {"frames_total", frames_total_},
                           {"sensor_time_ns", c.last_frame_time_ns.load()},
                           {"degrade_level", c.degrade_level.load()},
                           {"mesh",
                            {{"vertices", view->Vertices()},
                             {"triangles", view->Triangles()},
                             {"retired_chunks", view->retired.size()},
                             {"version", view->version}}},
                           {"frame", view->frame}};
  if (view->origin.valid) {
    status["origin"] = {view->origin.latitude_deg, view->origin.longitude_deg,
                        view->origin.altitude_m};
  }
  if (live_) {
    status["inputs"] = LiveSourceDetails(*live_);
    status["frames_rejected"] = c.frames_rejected.load();
  }
  status["disk"] = DiskJson();
  status["record"] = RecordJson();
  const SnapshotStats snapshots = snapshots_->Stats();
  if (snapshots.last) {
    status["snapshot"] = {{"sequence", snapshots.last->sequence},
                          {"path", snapshots.last->path.string()},
                          {"triangles", snapshots.last->triangles}};
  }
  return status;
}

nlohmann::json DaemonImpl::Stats() const {
  const CoreCounters& c = core_->Counters();
  const FrameQueueCounters& q = frame_queue_->Counters();
  const SourceCounters& cam = camera_->Counters();
  nlohmann::json poses = nlohmann::json::array();
  for (std::size_t i = 0; i < pose_queues_.size(); ++i) {
    const SourceCounters& pc = pose_sources_[i]->Counters();
    poses.push_back({{"name", pose_sources_[i]->Name()},
                     {"delivered", pc.delivered.load()},
                     {"bad_input", pc.bad_input.load()},
                     {"queue_depth", pose_queues_[i]->Depth()},
                     {"queue_overflows", pose_queues_[i]->Overflows()},
                     {"state", ToString(pose_threads_.empty() ? SourceState::kStarting
                                                              : pose_threads_[i]->State())}});
  }
  const SnapshotStats snapshots = snapshots_->Stats();
  const std::shared_ptr<const MapView> view = core_->View();
  nlohmann::json stats = {
      {"class", "STATS"},
      {"frames",
       {{"camera_delivered", cam.delivered.load()},
        {"camera_bad_input", cam.bad_input.load()},
        {"camera_device_errors", cam.device_errors.load()},
        {"camera_reconnects", cam.reconnects.load()},
        {"queued", q.published.load()},
        {"dropped_stale", q.dropped_stale.load()},
        {"dropped_queue_full", q.dropped_full.load()},
        {"dropped_no_pose", c.frames_no_pose.load()},
        {"rejected", c.frames_rejected.load()},
        {"taken", c.frames_taken.load()},
        {"processed", c.frames_processed.load()},
        {"keyframes", c.keyframes.load()}}},
      {"map",
       {{"retired_chunks", view->retired.size()},
        {"retired_pending_write", chunks_->PendingChunks()},
        {"triangles", view->Triangles()}}},
      {"stages",
       {{"frame_total", TimerJson(c.frame_total)},
        {"pose_wait", TimerJson(c.pose_wait)},
        {"frontend", TimerJson(c.frontend)},
        {"backend", TimerJson(c.backend)},
        {"publish", TimerJson(c.publish)},
        {"snapshot_last_ms", snapshots.last ? NanosToMillis(snapshots.last->duration_ns) : 0.0}}},
      {"queues",
       {{"frames_depth", frame_queue_->Depth()},
        {"frames_max_depth", q.max_depth.load()},
        {"frames_capacity", options_.sources.frame_queue},
        {"poses", poses}}},
      {"budget",
       {{"budget_ms", NanosToMillis(c.budget_ns.load())},
        {"overruns", c.budget_overruns.load()},
        {"degrade_level", c.degrade_level.load()},
        {"deferred_updates", c.deferred_updates.load()}}},
      {"poses_rejected", c.poses_rejected.load()},
      {"snapshots", {{"written", snapshots.written}, {"failures", snapshots.failures}}},
      {"watchdog", {{"pings", notifier_.Pings()}, {"withheld", notifier_.Withheld()}}}};
  {
    nlohmann::json& json = stats["map"];
    const CoreCounters& from = c;
    EDGECARVE_MAP_COUNTS_FIELDS(EDGECARVE_STATS_JSON_ATOMIC)
  }
  if (live_) stats["inputs"] = LiveSourceDetails(*live_);
  stats["disk"] = DiskJson();
  stats["record"] = RecordJson();
  return stats;
}

std::string DaemonImpl::StatusLine() const {
  const CoreCounters& c = core_->Counters();
  const std::shared_ptr<const MapView> view = core_->View();
  char line[160];
  std::snprintf(line, sizeof line, "%s: %llu frames, %llu points, %llu triangles, level %d",
                state_.load(), static_cast<unsigned long long>(c.frames_processed.load()),
                static_cast<unsigned long long>(c.points_total.load()),
                static_cast<unsigned long long>(view->Triangles()), c.degrade_level.load());
  const std::string disk = storage_->DiskStatusLine();
  return disk.empty() ? std::string(line) : std::string(line) + ", " + disk;
}

void DaemonImpl::Progress(bool final_line) {
  const TimestampNs now = MonotonicNowNs();
  const CoreCounters& c = core_->Counters();
  const std::uint64_t done = c.frames_taken.load();
  const double elapsed = NanosToSeconds(now - start_ns_);
  const double fps = elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0;
  if (tty_) {
    if (!final_line && now - last_progress_ns_ < 250 * kNanosPerMilli) return;
    last_progress_ns_ = now;
    constexpr int kWidth = 30;
    const double fraction =
        frames_total_ > 0 ? std::min(1.0, static_cast<double>(done) / double(frames_total_)) : 0.0;
    char bar[kWidth + 1];
    for (int i = 0; i < kWidth; ++i) bar[i] = i < static_cast<int>(fraction * kWidth) ? '#' : '.';
    bar[kWidth] = '\0';
    const double eta = fps > 0 && frames_total_ > done ? double(frames_total_ - done) / fps : 0.0;
    char line[200];
    const int n = std::snprintf(line, sizeof line, "\r[%s] %llu/%llu frames %.1f fps ETA %.0f s%s",
                                bar, static_cast<unsigned long long>(done),
                                static_cast<unsigned long long>(frames_total_), fps, eta,
                                final_line ? "\n" : "   ");
    [[maybe_unused]] ssize_t w = write(STDERR_FILENO, line, static_cast<std::size_t>(n));
    return;
  }
  const auto period = static_cast<DurationNs>(options_.log.progress_period_s * kNanosPerSecond);
  if (final_line || now - last_progress_ns_ < period) return;
  last_progress_ns_ = now;
  EC_LOG(kInfo, "progress") << done << "/" << frames_total_ << " frames, " << fps << " fps, "
                            << StatusLine();
}

void DaemonImpl::PrintSummary(const std::optional<SnapshotEvent>& final_snapshot) {
  const CoreCounters& c = core_->Counters();
  const FrameQueueCounters& q = frame_queue_->Counters();
  const double wall = NanosToSeconds(MonotonicNowNs() - start_ns_);
  const double sensor = SensorSeconds(c);
  const std::shared_ptr<const MapView> view = core_->View();
  const std::uint64_t dropped = q.dropped_stale.load() + q.dropped_full.load() +
                                c.frames_no_pose.load() + c.frames_rejected.load();
  EC_LOG(kInfo, "summary") << "frames " << c.frames_processed.load() << "/" << frames_total_
                           << " processed, " << dropped << " dropped (stale "
                           << q.dropped_stale.load() << ", queue full " << q.dropped_full.load()
                           << ", no pose " << c.frames_no_pose.load() << ", rejected "
                           << c.frames_rejected.load() << ")";
  EC_LOG(kInfo, "summary") << "points " << c.points_total.load() << ", triangles "
                           << view->Triangles() << " (" << view->retired.size()
                           << " retired chunks), keyframes " << c.keyframes.load()
                           << ", budget overruns " << c.budget_overruns.load();
  EC_LOG(kInfo, "summary") << "carving: " << c.updates_with_cameras_outside_o.load()
                           << " updates left a live camera outside carved space";
  EC_LOG(kInfo, "summary") << "time " << wall << " s for " << sensor
                           << " s of sensor data, real-time factor "
                           << (wall > 0 ? sensor / wall : 0.0) << "x, mean frame "
                           << c.frame_total.MeanMs() << " ms (front-end " << c.frontend.MeanMs()
                           << " ms, back-end " << c.backend.MeanMs() << " ms)";
  if (recorder_) {
    const RecordCounters& r = recorder_->Counters();
    EC_LOG(kInfo, "summary") << "recorded " << r.recorded.load() << " of " << r.offered.load()
                             << " frames, " << r.bytes.load() << " bytes (dropped: queue full "
                             << r.dropped_queue_full.load() << ", write failed "
                             << r.dropped_write_failed.load() << ", after the limit "
                             << r.dropped_after_limit.load() << ", low disk space "
                             << r.dropped_low_space.load() << "), " << recorder_->State();
  }
  if (final_snapshot) {
    EC_LOG(kInfo, "summary") << "mesh " << final_snapshot->path.string() << " (also "
                             << snapshots_->LatestPath().string() << ")";
  } else {
    EC_LOG(kWarning, "summary") << "no final snapshot written";
  }
}

}  // namespace edgecarve
