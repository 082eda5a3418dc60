// The live sources of the daemon built from `sources` (no replay path):
// the camera (V4L2 or GigE), and one vehicle pose source, either GNSS alone
// (GnssPoseSource) or, when CAN odometry is configured, GNSS + CAN through
// the EKF of drivers/fusion (FusedPoseSource, >= 50 Hz on a fixed grid).
//
// Log inputs (sources.gnss.driver nmea_log, sources.can.driver candump_log)
// are replayed on the daemon clock with one shared shift (LogReplayOptions,
// drivers/fusion/log_replay.h), so that they line up with a live camera.
//
// A DBC whose mapping cannot be bound (an unknown or malformed signal) does
// not stop the daemon when GNSS is configured: CAN odometry is disabled,
// logged as an error with the DBC file:line, reported in the status, and
// the poses come from GNSS alone.
//
// Threading: built on the main thread; the sources then belong to their
// threads; Details() reads only atomics and immutable state (any thread).
#pragma once

#include <nlohmann/json.hpp>

#include <functional>
#include <memory>
#include <string>

#include "daemon/options.h"
#include "drivers/fusion/fused_pose_source.h"
#include "drivers/interface/camera_source.h"
#include "drivers/interface/pose_source.h"

namespace edgecarve {

struct LiveSources {
  std::unique_ptr<CameraSource> camera;
  std::unique_ptr<PoseSource> poses;
  // Views for the status (owned above, or by the daemon once moved there).
  CameraSource* camera_view = nullptr;
  PoseSource* poses_view = nullptr;
  FusedPoseSource* fused = nullptr;  // when the poses are fused
  std::string can_disabled;          // why CAN odometry was dropped at start ("" = it was not)
  bool log_inputs = false;           // some input is a replayed log
  DurationNs log_shift_ns = 0;       // shift applied to the log records
  bool log_paced = true;
};

// Where the raw inputs go as they are read, for a recording (empty: nowhere).
// Called on the pose thread; must not block.
struct RawInputTaps {
  std::function<void(std::string line)> can;   // candump -l lines
  std::function<void(std::string line)> gnss;  // NMEA sentences or gpsd JSON, as read
};

// Throws InputError naming the device or file for anything that cannot be built.
LiveSources OpenLiveSources(const SourceOptions& options, const RawInputTaps& taps = {});

// Per-input counters for STATUS and STATS ("inputs").
nlohmann::json LiveSourceDetails(const LiveSources& live);

}  // namespace edgecarve
