#include "daemon/options.h"

#include <cmath>
#include <tuple>

namespace edgecarve {
namespace {

bool Finite(double v) { return std::isfinite(v); }

std::string Prefixed(const char* prefix, const std::string& reason) {
  return reason.empty() ? reason : std::string(prefix) + reason;
}

}  // namespace

std::string LogOptions::Check() const {
  if (!(Finite(progress_period_s) && progress_period_s > 0.0)) {
    return "progress_period_s must be > 0";
  }
  return {};
}

std::string ServerOptions::Check() const {
  if (enabled && socket_path.empty()) return "socket_path must not be empty";
  if (socket_path.size() > 107) return "socket_path longer than 107 bytes (sun_path limit)";
  if (max_clients < 64 || max_clients > 4096) return "max_clients must be in [64, 4096]";
  if (max_request_bytes < 64 || max_request_bytes > (1 << 20)) {
    return "max_request_bytes must be in [64, 1048576]";
  }
  if (max_mesh_bytes < 1024) return "max_mesh_bytes must be >= 1024";
  if (max_output_bytes < max_mesh_bytes + 65536) {
    return "max_output_bytes must exceed max_mesh_bytes by at least 65536";
  }
  return {};
}

std::string SnapshotOptions::Check() const {
  if (!(Finite(period_s) && period_s >= 0.0)) return "period_s must be >= 0";
  if (period_s > 0.0 && period_s < 0.1) return "period_s must be 0 or >= 0.1";
  if (keep < 1 || keep > 10000) return "keep must be in [1, 10000]";
  if (!(Finite(view_period_s) && view_period_s >= 0.01 && view_period_s <= 60.0)) {
    return "view_period_s must be in [0.01, 60]";
  }
  return {};
}

std::string ExtrinsicOptions::Check() const {
  if (translation_m.size() != 3) return "translation_m must have 3 numbers";
  if (rpy_deg.size() != 3) return "rpy_deg must have 3 numbers";
  for (double v : translation_m) {
    if (!Finite(v)) return "translation_m must be finite";
  }
  for (double v : rpy_deg) {
    if (!Finite(v) || std::abs(v) > 360.0) return "rpy_deg must be finite, within +-360";
  }
  return {};
}

std::string MapOptions::Check() const {
  if (!(Finite(tile_m) && tile_m >= 1.0 && tile_m <= 100000.0)) {
    return "tile_m must be in [1, 100000]";
  }
  if (disk_budget_mb < 0) return "disk_budget_mb must be >= 0";
  if (min_free_mb < 0) return "min_free_mb must be >= 0";
  return {};
}

// The registered backend `driver` names, with its options; reason says
// why there is none ("" for "none").
template <typename B>
const B* SelectedBackend(const std::string& driver, const std::vector<B>& backends) {
  for (const B& b : backends) {
    if (b.info.name == driver) return &b;
  }
  return nullptr;
}

template <typename B>
std::string CheckSelected(const std::string& driver, const std::vector<B>& backends,
                          const BackendOptionSet& options) {
  if (driver == kNoDriver) return {};
  if (SelectedBackend(driver, backends) == nullptr) {
    return "driver '" + driver + "' is not a backend of this build (edgecarved --version)";
  }
  return Prefixed((driver + ".").c_str(), options.Find(driver)->Check());
}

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

std::string LiveCameraOptions::Check() const {
  if (driver == kNoDriver) return {};
  if (SelectedBackend(driver, BuiltInBackends().Cameras()) != nullptr) {
    if (auto r = Intrinsics().Check(); !r.empty()) {
      return "fx/fy/cx/cy with the driver's width/height: " + r;
    }
  }
  return CheckSelected(driver, BuiltInBackends().Cameras(), backends);
}

std::string LiveGnssOptions::Check() const {
  if (!(Finite(min_speed_for_course_mps) && min_speed_for_course_mps >= 0.0)) {
    return "min_speed_for_course_mps must be >= 0";
  }
  if (!origin.empty()) {
    if (origin.size() != 3) return "origin must be [lat_deg, lon_deg, alt_m]";
    const GeoOrigin geo{origin[0], origin[1], origin[2], true};
    if (auto r = geo.Check(); !r.empty()) return "origin: " + r;
  }
  if (driver == kNoDriver) return {};
  if (origin.size() != 3) return "origin must be [lat_deg, lon_deg, alt_m]";
  return CheckSelected(driver, BuiltInBackends().Gnss(), backends);
}

std::string LiveCanOptions::Check() const {
  if (driver == kNoDriver) return {};
  if (auto r = CheckSelected(driver, BuiltInBackends().Can(), backends); !r.empty()) return r;
  std::string reason = odometry.Check();
  if (reason.rfind("can: ", 0) == 0) reason.erase(0, 5);  // the driver's own prefix
  return Prefixed("odometry.", reason);
}

std::string LogReplayOptions::Check() const {
  if (log_start_ns < 0) return "log_start_ns must be >= 0";
  if (anchor_realtime_ns < 0) return "anchor_realtime_ns must be >= 0";
  return {};
}

const DriveBackend* SourceOptions::SelectedDrive() const {
  for (const DriveBackend& b : BuiltInBackends().Drives()) {
    if (b.selected(*drives.Find(b.info.name))) return &b;
  }
  return nullptr;
}

std::string SourceOptions::Check() const {
  // Every drive's options are checked, selected or not, like the replay
  // section always was.
  for (const auto& [name, options] : drives.Entries()) {
    if (auto r = options->Check(); !r.empty()) return name + "." + r;
  }
  if (auto r = camera.Check(); !r.empty()) return "camera." + r;
  if (auto r = gnss.Check(); !r.empty()) return "gnss." + r;
  if (auto r = can.Check(); !r.empty()) return "can." + r;
  if (can.driver != kNoDriver && gnss.origin.size() != 3) {
    return "gnss.origin must be [lat_deg, lon_deg, alt_m] for CAN poses too";
  }
  if (auto r = fusion.Check(); !r.empty()) return "fusion." + r;
  if (auto r = log_replay.Check(); !r.empty()) return "log_replay." + r;
  if (auto r = vehicle_from_camera.Check(); !r.empty()) return "vehicle_from_camera." + r;
  if (frame_queue < 1 || frame_queue > 256) return "frame_queue must be in [1, 256]";
  if (max_frame_lag < 1 || max_frame_lag > frame_queue) {
    return "max_frame_lag must be in [1, frame_queue]";
  }
  if (pose_queue < 16 || pose_queue > (1 << 20)) return "pose_queue must be in [16, 1048576]";
  if (!(Finite(pose_wait_ms) && pose_wait_ms >= 0.0 && pose_wait_ms <= 10000.0)) {
    return "pose_wait_ms must be in [0, 10000]";
  }
  if (!(Finite(max_pose_gap_ms) && max_pose_gap_ms > 0.0)) return "max_pose_gap_ms must be > 0";
  if (!(Finite(read_timeout_ms) && read_timeout_ms >= 1.0 && read_timeout_ms <= 1000.0)) {
    return "read_timeout_ms must be in [1, 1000]";
  }
  return {};
}

std::string BudgetOptions::Check() const {
  if (!(Finite(frame_budget_ms) && frame_budget_ms >= 0.0)) return "frame_budget_ms must be >= 0";
  if (degrade_after < 1) return "degrade_after must be >= 1";
  if (recover_after < 1) return "recover_after must be >= 1";
  if (max_level < 0 || max_level > 8) return "max_level must be in [0, 8]";
  return {};
}

std::string DebugOptions::Check() const {
  if (stall_core_after_frames < 0) return "stall_core_after_frames must be >= 0";
  return {};
}

std::string DaemonOptions::Check() const {
  if (state_dir.empty()) return "state_dir must not be empty";
  if (auto r = log.Check(); !r.empty()) return "log." + r;
  if (auto r = server.Check(); !r.empty()) return "server." + r;
  if (auto r = snapshots.Check(); !r.empty()) return "snapshots." + r;
  if (auto r = map.Check(); !r.empty()) return "map." + r;
  if (auto r = sources.Check(); !r.empty()) return "sources." + r;
  if (auto r = budget.Check(); !r.empty()) return "budget." + r;
  if (auto r = debug.Check(); !r.empty()) return "debug." + r;
  if (auto r = frontend.Check(); !r.empty()) return "frontend." + r;
  return Prefixed("carving.", carving.Check());
}

}  // namespace edgecarve
