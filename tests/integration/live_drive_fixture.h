// A generated drive turned into what a vehicle's live sensors would deliver,
// for end-to-end tests of edgecarved's live sources:
//  - camera frames (grey, the drive's images) with their drive times;
//  - an NMEA log (RMC + GGA per frame, RTK quality) and a candump log
//    (speed + yaw rate at 100 Hz in tests/data/can/odometry.dbc's encoding),
//    both derived from the drive's ground-truth OXTS records, so that the
//    fused poses reproduce the poses the images were rendered from;
//  - optionally bad input mixed in (corrupt sentences, bad checksums,
//    unknown CAN ids, a malformed log line, a DBC with malformed lines);
//  - the daemon configuration for a live camera with those logs replayed on
//    the daemon clock (sources.log_replay: the drive's first frame time maps
//    to `epoch_realtime_ns`), which is also when the fake camera serves frame 0.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/common/camera.h"
#include "core/common/geo.h"
#include "core/common/pose.h"

namespace edgecarve::testing {

struct LiveDrive {
  std::filesystem::path dir;                      // the drive folder (KITTI raw layout)
  std::vector<std::vector<std::uint8_t>> frames;  // grey pixels, frame order
  std::vector<TimestampNs> frame_times;           // drive clock
  PinholeIntrinsics intrinsics;
  Rigid3d vehicle_from_camera = Rigid3d::Identity();
  GeoOrigin origin;
  double fps = 5.0;
};

// Renders the drive with edgecarve-sim; empty dir (and *why) when not built.
LiveDrive MakeLiveDrive(const std::filesystem::path& out, int frames, double fps, std::string* why);

struct BadInputCounts {
  int corrupt_sentences = 0;   // garbage and bad-checksum NMEA lines
  int unknown_can_frames = 0;  // ids the DBC does not know
  int malformed_can_lines = 0;
  int dbc_errors = 0;  // malformed DBC lines
};

struct LogFiles {
  std::filesystem::path nmea, candump, dbc;
  BadInputCounts bad;
};

// Writes the NMEA log, the candump log and the DBC into `dir`.
LogFiles WriteLogs(const LiveDrive& drive, const std::filesystem::path& dir, bool bad_input);

// YAML for the camera section `camera_yaml` (driver, size, device) and the logs.
std::string LiveConfig(const LiveDrive& drive, const LogFiles& logs, const std::string& camera_yaml,
                       TimestampNs epoch_realtime_ns);

// Writes the frames as raw grey files (for the V4L2 shim); the colon list.
std::string WriteRawFrames(const LiveDrive& drive, const std::filesystem::path& dir);

}  // namespace edgecarve::testing
