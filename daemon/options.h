// The daemon's own tunables: server, snapshots, sources and queues, budget.
//
// Parsed from the YAML configuration in daemon/config.h together with the
// options of the core modules; each struct validates itself with Check().
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/carving/carver_options.h"
#include "core/frontend/frontend_options.h"
#include "drivers/can/can_odometry.h"
#include "drivers/fusion/fusion_filter.h"
#include "drivers/registry/backend_registry.h"

namespace edgecarve {

enum class ConfigLogLevel { kDebug, kInfo, kWarning, kError };

struct LogOptions {
  ConfigLogLevel level = ConfigLogLevel::kInfo;
  double progress_period_s = 5.0;  // periodic progress line when stderr is not a TTY, seconds

  void Check() const;  // throws OptionError
};

struct ServerOptions {
  bool enabled = true;
  std::string socket_path = "/run/edgecarve.sock";  // bound unless systemd passes a socket
  std::string socket_group;                    // group owning the socket (mode 0660); empty = ours
  int max_clients = 64;                        // further connections get an ERROR and are closed
  int max_request_bytes = 4096;                // longest request line, bytes
  std::int64_t max_output_bytes = 64LL << 20;  // queued reply bytes per client before disconnect
  // Largest reply built at once, bytes: a ?MESH part (center + radius) and a
  // ?CHANGES batch. The whole map (?MESH without a radius) is streamed one
  // piece file at a time as the client reads, whatever its size.
  std::int64_t max_mesh_bytes = 48LL << 20;

  void Check() const;  // throws OptionError
};

struct SnapshotOptions {
  double period_s = 10.0;      // a snapshot every period; 0 = only on request and at exit, seconds
  int keep = 5;                // numbered snapshots kept in the state directory
  bool final_snapshot = true;  // write one when stopping
  // How often the core publishes a copy of the live mesh for snapshots and
  // ?MESH queries (their staleness bound), seconds.
  double view_period_s = 0.5;

  void Check() const;  // throws OptionError
};

// Rigid transform given as translation + roll/pitch/yaw (R = Rz Ry Rx).
struct ExtrinsicOptions {
  bool from_source = true;  // take it from the replay calibration when it has one
  std::vector<double> translation_m{0.0, 0.0, 0.0};  // vehicle_from_camera translation, metres
  std::vector<double> rpy_deg{0.0, 0.0, 0.0};        // roll, pitch, yaw, degrees

  void Check() const;  // throws OptionError
};

// Backend selection: `driver` names a registered backend of the kind
// (drivers/registry/backend_registry.h) or is "none"; `backends` holds the
// options of every registered backend of the kind, one section each named
// after it, and only the selected backend's options are checked.
inline constexpr const char* kNoDriver = "none";

// The live camera, used when no drive (replay) is selected.
struct LiveCameraOptions {
  std::string driver = kNoDriver;
  // Rectified pinhole intrinsics of the live camera at the delivered size.
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;  // pixels
  BackendOptionSet backends{BuiltInBackends().Cameras()};

  PinholeIntrinsics Intrinsics() const;
  void Check() const;  // throws OptionError
};

// The live GNSS input (e.g. gpsd, an NMEA serial device, an NMEA log file
// replayed on the daemon clock, see LogReplayOptions).
struct LiveGnssOptions {
  std::string driver = kNoDriver;
  // World anchor [lat_deg, lon_deg, alt_m] of a new map; empty = the first
  // GNSS fix, persisted in the map's journal. A resumed map keeps its own,
  // so that the maps of every run share one frame. Also the anchor of the
  // fused GNSS + CAN poses; CAN odometry without GNSS needs it.
  std::vector<double> origin;
  double min_speed_for_course_mps = 1.0;  // course over ground is noise when slower, m/s
  BackendOptionSet backends{BuiltInBackends().Gnss()};

  void Check() const;  // throws OptionError
};

// CAN odometry (e.g. a SocketCAN interface or a candump log), decoded with
// a DBC. When set, the poses come from FusedPoseSource (GNSS + CAN through
// the EKF in drivers/fusion) instead of GNSS alone.
struct LiveCanOptions {
  std::string driver = kNoDriver;
  BackendOptionSet backends{BuiltInBackends().Can()};
  CanOdometryOptions odometry;  // dbc_path and the signal mapping (drivers/can/can_odometry.h)
  // Malformed DBC lines are skipped, logged with file:line and counted
  // instead of refusing the file (a mapped signal on such a line still fails).
  bool lenient_dbc = true;

  void Check() const;  // throws OptionError
};

// Log inputs (nmea_log, candump_log) on the daemon clock: every record time
// t becomes t + (anchor_realtime_ns - log_start_ns), shared by all log
// inputs so that they stay aligned with each other; paced, a record is
// released when CLOCK_REALTIME reaches its shifted time (drivers/fusion/log_replay.h).
struct LogReplayOptions {
  bool pace = true;  // false: as fast as read (shifted only)
  // Log time mapped to the anchor; 0 = the earliest first record of the log inputs, ns.
  std::int64_t log_start_ns = 0;
  // CLOCK_REALTIME instant of log_start_ns; 0 = when the daemon opens its sources, ns.
  std::int64_t anchor_realtime_ns = 0;

  void Check() const;  // throws OptionError
};

struct SourceOptions {
  // Recorded drives (the replay backend's section sources.replay); a
  // selected drive replaces the live sources.
  BackendOptionSet drives{BuiltInBackends().Drives()};
  LiveCameraOptions camera;
  LiveGnssOptions gnss;
  LiveCanOptions can;
  FusionOptions fusion;  // drivers/fusion/fusion_filter.h; origin comes from gnss.origin
  LogReplayOptions log_replay;
  ExtrinsicOptions vehicle_from_camera;
  int frame_queue = 4;          // ready frames the camera thread may queue (slots = this + 2)
  int max_frame_lag = 2;        // the core keeps at most this many queued frames; older ones drop
  int pose_queue = 4096;        // pose samples queued per pose source (overflow is an error)
  double pose_wait_ms = 200.0;  // how long a frame waits for a later pose, milliseconds
  double max_pose_gap_ms = 500.0;  // bracketing poses farther apart do not interpolate, ms
  double read_timeout_ms = 100.0;  // driver Read() timeout (stop latency), milliseconds

  // The first registered drive whose options select it; nullptr = live sources.
  const DriveBackend* SelectedDrive() const;
  void Check() const;  // throws OptionError
};

struct BudgetOptions {
  // Per-frame processing budget; 0 = the camera's frame period measured from
  // the timestamps. Milliseconds.
  double frame_budget_ms = 0.0;
  // Overruns in a row before the core degrades one more step, and frames
  // within budget in a row before it recovers one step.
  int degrade_after = 2;
  int recover_after = 10;
  int max_level = 4;  // deepest degradation step (see docs/DAEMON.md)

  void Check() const;  // throws OptionError
};

// Test hooks, off by default; documented in docs/DAEMON.md.
struct DebugOptions {
  // The core thread stops making progress after this many frames (0 = never),
  // so that tests can watch the systemd watchdog pings stop.
  std::int64_t stall_core_after_frames = 0;

  void Check() const;  // throws OptionError
};

// Whether a start continues the map of the state directory.
enum class ResumeMode {
  kAuto,    // live sources resume, a replay starts a new map
  kAlways,  // resume (a replay whose origin or frame differs still starts a new one)
  kNever,   // always a new map (the older ones stay on disk)
};

// The map on disk (docs/DAEMON.md, "State directory").
struct MapOptions {
  ResumeMode resume = ResumeMode::kAuto;
  double tile_m = 100.0;  // side of the square tiles frozen surface is stored in, metres
  // Disk budget of the state directory; when reached, new frozen chunks are
  // not stored (counted, logged, in STATUS) and nothing is deleted. 0 = none.
  std::int64_t disk_budget_mb = 0;
  // The budget also counts as reached while the file system has less free
  // space than this, MiB.
  std::int64_t min_free_mb = 64;

  void Check() const;  // throws OptionError
};

// Recording of what the core processes (daemon/recorder.h, docs/RECORDING.md).
struct RecordOptions {
  std::string dir;  // the recording's folder; "" = no recording
  // Recording stops (mapping goes on) before it would grow past this; 0 = no limit, bytes.
  std::int64_t max_bytes = 8LL << 30;
  // While the recording's file system has less free space than this, frames
  // and lines are not recorded (counted), so the map keeps room; MiB.
  std::int64_t min_free_mb = 512;
  int queue_frames = 16;    // frames waiting for the disk; more are dropped (counted)
  int queue_lines = 8192;   // raw CAN/GNSS lines waiting for the disk; more are dropped
  int png_compression = 1;  // zlib level of the PNG frames, 0..9 (1: fast, 9: smallest)

  void Check() const;  // throws OptionError
};

struct DaemonOptions {
  std::string state_dir = "/var/lib/edgecarve";  // snapshots, retired surface chunks
  LogOptions log;
  ServerOptions server;
  SnapshotOptions snapshots;
  MapOptions map;
  SourceOptions sources;
  BudgetOptions budget;
  DebugOptions debug;
  RecordOptions record;
  FrontendOptions frontend;
  CarverOptions carving;

  void Check() const;  // throws OptionError
};

}  // namespace edgecarve
