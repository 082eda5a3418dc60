#include "daemon/options.h"

#include <cmath>
#include <tuple>

#include "core/common/options.h"

namespace edgecarve {

void LogOptions::Check() const {
  if (!Positive(progress_period_s))
    throw BadOption("progress_period_s", progress_period_s, "must be > 0");
}

void ServerOptions::Check() const {
  if (enabled && socket_path.empty())
    throw BadOption("socket_path", socket_path, "must not be empty");
  if (socket_path.size() > 107) {
    throw BadOption("socket_path", socket_path, "must be at most 107 bytes (sun_path limit)");
  }
  if (max_clients < 64 || max_clients > 4096)
    throw BadOption("max_clients", max_clients, "must be in [64, 4096]");
  if (max_request_bytes < 64 || max_request_bytes > (1 << 20)) {
    throw BadOption("max_request_bytes", max_request_bytes, "must be in [64, 1048576]");
  }
  if (max_mesh_bytes < 1024) throw BadOption("max_mesh_bytes", max_mesh_bytes, "must be >= 1024");
  if (max_output_bytes < max_mesh_bytes + 65536) {
    throw BadOption(
        "max_output_bytes", max_output_bytes,
        "must exceed max_mesh_bytes (" + OptionValueText(max_mesh_bytes) + ") by at least 65536");
  }
}

void SnapshotOptions::Check() const {
  if (!NonNegative(period_s)) throw BadOption("period_s", period_s, "must be >= 0");
  if (period_s > 0.0 && period_s < 0.1)
    throw BadOption("period_s", period_s, "must be 0 or >= 0.1");
  if (keep < 1 || keep > 10000) throw BadOption("keep", keep, "must be in [1, 10000]");
  if (!(Finite(view_period_s) && view_period_s >= 0.01 && view_period_s <= 60.0)) {
    throw BadOption("view_period_s", view_period_s, "must be in [0.01, 60]");
  }
}

void ExtrinsicOptions::Check() const {
  if (translation_m.size() != 3)
    throw BadOption("translation_m", translation_m, "must have 3 numbers");
  if (rpy_deg.size() != 3) throw BadOption("rpy_deg", rpy_deg, "must have 3 numbers");
  for (double v : translation_m) {
    if (!Finite(v)) throw BadOption("translation_m", translation_m, "must be finite");
  }
  for (double v : rpy_deg) {
    if (!Finite(v) || std::abs(v) > 360.0)
      throw BadOption("rpy_deg", rpy_deg, "must be finite, within +-360");
  }
}

void MapOptions::Check() const {
  if (!(Finite(tile_m) && tile_m >= 1.0 && tile_m <= 100000.0)) {
    throw BadOption("tile_m", tile_m, "must be in [1, 100000]");
  }
  if (disk_budget_mb < 0) throw BadOption("disk_budget_mb", disk_budget_mb, "must be >= 0");
  if (min_free_mb < 0) throw BadOption("min_free_mb", min_free_mb, "must be >= 0");
}

namespace {

// The registered backend `driver` names; nullptr for "none" or a name that
// is not registered.
template <typename B>
const B* SelectedBackend(const std::string& driver, const std::vector<B>& backends) {
  for (const B& b : backends) {
    if (b.info.name == driver) return &b;
  }
  return nullptr;
}

// The selected backend's options, checked in its section (named after it).
template <typename B>
void CheckSelected(const std::string& driver, const std::vector<B>& backends,
                   const BackendOptionSet& options) {
  if (driver == kNoDriver) return;
  if (SelectedBackend(driver, backends) == nullptr) {
    throw BadOption("driver", driver, "is not a backend of this build (edgecarved --version)");
  }
  CheckSection(driver, *options.Find(driver));
}

}  // namespace

PinholeIntrinsics LiveCameraOptions::Intrinsics() const {
  PinholeIntrinsics k;
  k.fx = fx;
  k.fy = fy;
  k.cx = cx;
  k.cy = cy;
  if (const auto* b = SelectedBackend(driver, BuiltInBackends().Cameras())) {
    std::tie(k.width, k.height) = b->image_size(*backends.Find(driver));
  }
  return k;
}

void LiveCameraOptions::Check() const {
  if (driver == kNoDriver) return;
  if (SelectedBackend(driver, BuiltInBackends().Cameras()) != nullptr) {
    // fx..cy are keys of this section; the size is the driver's.
    try {
      Intrinsics().Check();
    } catch (const OptionError& e) {
      if (e.field() == "width" || e.field() == "height") throw e.InSection(driver);
      throw;
    }
  }
  CheckSelected(driver, BuiltInBackends().Cameras(), backends);
}

void LiveGnssOptions::Check() const {
  if (!NonNegative(min_speed_for_course_mps)) {
    throw BadOption("min_speed_for_course_mps", min_speed_for_course_mps, "must be >= 0");
  }
  if (!origin.empty()) {
    if (origin.size() != 3) throw BadOption("origin", origin, "must be [lat_deg, lon_deg, alt_m]");
    const GeoOrigin geo{origin[0], origin[1], origin[2], true};
    CheckSection("origin", geo);
  }
  if (driver == kNoDriver) return;
  CheckSelected(driver, BuiltInBackends().Gnss(), backends);
}

void LiveCanOptions::Check() const {
  if (driver == kNoDriver) return;
  CheckSelected(driver, BuiltInBackends().Can(), backends);
  CheckSection("odometry", odometry);
}

void LogReplayOptions::Check() const {
  if (log_start_ns < 0) throw BadOption("log_start_ns", log_start_ns, "must be >= 0");
  if (anchor_realtime_ns < 0)
    throw BadOption("anchor_realtime_ns", anchor_realtime_ns, "must be >= 0");
}

const DriveBackend* SourceOptions::SelectedDrive() const {
  for (const DriveBackend& b : BuiltInBackends().Drives()) {
    if (b.selected(*drives.Find(b.info.name))) return &b;
  }
  return nullptr;
}

void SourceOptions::Check() const {
  // Every drive's options are checked, selected or not, like the replay
  // section always was.
  for (const auto& [name, options] : drives.Entries()) CheckSection(name, *options);
  CheckSection("camera", camera);
  CheckSection("gnss", gnss);
  CheckSection("can", can);
  // With GNSS the first fix can anchor the world; CAN odometry alone cannot.
  if (can.driver != kNoDriver && gnss.driver == kNoDriver && gnss.origin.size() != 3) {
    throw BadOption("gnss.origin", gnss.origin,
                    "must be [lat_deg, lon_deg, alt_m] for CAN poses without GNSS");
  }
  CheckSection("fusion", fusion);
  CheckSection("log_replay", log_replay);
  CheckSection("vehicle_from_camera", vehicle_from_camera);
  if (frame_queue < 1 || frame_queue > 256)
    throw BadOption("frame_queue", frame_queue, "must be in [1, 256]");
  if (max_frame_lag < 1 || max_frame_lag > frame_queue) {
    throw BadOption(
        "max_frame_lag", max_frame_lag,
        "must be in [1, frame_queue] (frame_queue is " + OptionValueText(frame_queue) + ")");
  }
  if (pose_queue < 16 || pose_queue > (1 << 20))
    throw BadOption("pose_queue", pose_queue, "must be in [16, 1048576]");
  if (!(Finite(pose_wait_ms) && pose_wait_ms >= 0.0 && pose_wait_ms <= 10000.0)) {
    throw BadOption("pose_wait_ms", pose_wait_ms, "must be in [0, 10000]");
  }
  if (!Positive(max_pose_gap_ms))
    throw BadOption("max_pose_gap_ms", max_pose_gap_ms, "must be > 0");
  if (!(Finite(read_timeout_ms) && read_timeout_ms >= 1.0 && read_timeout_ms <= 1000.0)) {
    throw BadOption("read_timeout_ms", read_timeout_ms, "must be in [1, 1000]");
  }
}

void BudgetOptions::Check() const {
  if (!NonNegative(frame_budget_ms))
    throw BadOption("frame_budget_ms", frame_budget_ms, "must be >= 0");
  if (degrade_after < 1) throw BadOption("degrade_after", degrade_after, "must be >= 1");
  if (recover_after < 1) throw BadOption("recover_after", recover_after, "must be >= 1");
  if (max_level < 0 || max_level > 8) throw BadOption("max_level", max_level, "must be in [0, 8]");
}

void DebugOptions::Check() const {
  if (stall_core_after_frames < 0) {
    throw BadOption("stall_core_after_frames", stall_core_after_frames, "must be >= 0");
  }
}

void RecordOptions::Check() const {
  if (max_bytes < 0) throw BadOption("max_bytes", max_bytes, "must be >= 0");
  if (min_free_mb < 0) throw BadOption("min_free_mb", min_free_mb, "must be >= 0");
  if (queue_frames < 1 || queue_frames > 1024) {
    throw BadOption("queue_frames", queue_frames, "must be in [1, 1024]");
  }
  if (queue_lines < 16 || queue_lines > 1000000) {
    throw BadOption("queue_lines", queue_lines, "must be in [16, 1000000]");
  }
  if (png_compression < 0 || png_compression > 9) {
    throw BadOption("png_compression", png_compression, "must be in [0, 9]");
  }
}

void DaemonOptions::Check() const {
  if (state_dir.empty()) throw BadOption("state_dir", state_dir, "must not be empty");
  CheckSection("log", log);
  CheckSection("server", server);
  CheckSection("snapshots", snapshots);
  CheckSection("map", map);
  CheckSection("sources", sources);
  CheckSection("budget", budget);
  CheckSection("debug", debug);
  CheckSection("record", record);
  CheckSection("frontend", frontend);
  CheckSection("carving", carving);
}

}  // namespace edgecarve
