// Options of the synthetic urban drive generator (edgecarve-sim).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "core/common/camera.h"
#include "core/common/time.h"

namespace edgecarve::sim {

enum class PathShape { kStraight, kCurves, kSBends, kJunctionTurns };

std::optional<PathShape> ParsePathShape(std::string_view name);  // straight|curves|sbends|turns
const char* PathShapeName(PathShape shape);

struct SimOptions {
  // Drive.
  std::uint64_t seed = 1;
  int frames = 100;         // images = OXTS records = scans
  double fps = 10.0;        // Hz
  double speed_mps = 10.0;  // m/s, constant along the path
  PathShape path = PathShape::kCurves;
  double initial_heading_deg = 15.0;  // ENU heading at the start, 0 = east, counter-clockwise
  double turn_radius_m = 20.0;        // radius of the 90-degree junction turns, m

  // Geodetic anchor of the scene (the road surface under the first IMU position).
  double origin_lat_deg = 48.137154;
  double origin_lon_deg = 11.576124;
  double origin_alt_m = 519.0;                                 // ellipsoidal height, m
  TimestampNs start_time_ns = 1773482400LL * kNanosPerSecond;  // 2026-03-14 10:00:00 UTC
  int drive_number = 1;                                        // NNNN of <date>_drive_NNNN_sync

  // Camera (rectified cam 0).
  PinholeIntrinsics intrinsics{721.5377, 721.5377, 609.5593, 172.854, 1242, 375};
  double camera_height_m = 1.65;     // optical centre above the road, m
  int supersampling = 2;             // samples per pixel along each axis, 1..4
  double sensor_noise_dn = 1.0;      // Gaussian read noise sigma, 8-bit grey levels; 0 = off
  double exposure_variation = 0.15;  // relative amplitude of slow gain changes; 0 = off
  int motion_blur_samples = 1;       // sub-frames averaged over the exposure; 1 = off
  double exposure_time_s = 0.008;    // s, span of the motion blur
  double body_motion_deg = 0.3;      // amplitude of roll/pitch body oscillation, deg; 0 = level

  // Scene.
  double tile_length_m = 50.0;  // scene generated and dropped in tiles of this path length
  bool moving_car = false;      // an oncoming car in the left lane (not in gt_mesh.ply)
  // Movers (implies the oncoming car): two cars ahead in the ego lane pulling
  // away at +1.5 and +4 m/s, a crossing car, a pedestrian walking toward the
  // vehicle on the right sidewalk; none in gt_mesh.ply, all in movers.txt.
  bool traffic = false;

  // Lidar (HDL-64E-like, instantaneous scan at the frame time).
  bool lidar = true;
  int lidar_azimuth_steps = 1000;  // firings per revolution per beam
  double lidar_max_range_m = 120.0;
  // Also write each scan in the world frame as velodyne_points/world_ply/%010d.ply.
  bool lidar_world_ply = false;

  // Pose noise written to the OXTS files only (images and scans stay exact).
  // Record 0 is always exact: it anchors the reader's world frame.
  double pose_jitter_m = 0.0;          // white horizontal position noise sigma, m
  double pose_jitter_rad = 0.0;        // white yaw noise sigma, rad
  double pose_drift_m_per_100m = 0.0;  // horizontal drift growing with distance, m per 100 m

  // Outputs.
  bool images = true;
  bool gt_mesh = true;
  int png_compression = 1;  // zlib level 0..9

  std::string Check() const;
  double DurationSeconds() const { return (frames - 1) / fps; }
  double LengthMeters() const { return speed_mps * DurationSeconds(); }
  DurationNs FramePeriodNs() const;
};

}  // namespace edgecarve::sim
