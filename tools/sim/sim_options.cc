#include "tools/sim/sim_options.h"

#include <cmath>

#include "core/common/options.h"

namespace edgecarve::sim {

std::optional<PathShape> ParsePathShape(std::string_view name) {
  if (name == "straight") return PathShape::kStraight;
  if (name == "curves") return PathShape::kCurves;
  if (name == "sbends") return PathShape::kSBends;
  if (name == "turns") return PathShape::kJunctionTurns;
  return std::nullopt;
}

const char* PathShapeName(PathShape shape) {
  switch (shape) {
    case PathShape::kStraight:
      return "straight";
    case PathShape::kCurves:
      return "curves";
    case PathShape::kSBends:
      return "sbends";
    case PathShape::kJunctionTurns:
      return "turns";
  }
  return "?";
}

DurationNs SimOptions::FramePeriodNs() const { return SecondsToNanos(1.0 / fps); }

std::string SimOptions::Check() const {
  auto finite = [](double v) { return std::isfinite(v); };
  if (frames <= 0) return "frames must be positive";
  if (!(finite(fps) && fps > 0.0 && fps <= 1000.0)) return "fps must be in (0, 1000]";
  if (!(finite(speed_mps) && speed_mps >= 0.0 && speed_mps <= 60.0)) {
    return "speed must be in [0, 60] m/s";
  }
  if (!finite(initial_heading_deg)) return "initial heading must be finite";
  if (!(finite(turn_radius_m) && turn_radius_m >= 12.0 && turn_radius_m <= 200.0)) {
    return "turn radius must be in [12, 200] m";
  }
  if (!(finite(origin_lat_deg) && std::abs(origin_lat_deg) <= 85.0)) {
    return "origin latitude must be within [-85, 85] degrees";
  }
  if (!(finite(origin_lon_deg) && std::abs(origin_lon_deg) <= 180.0)) {
    return "origin longitude must be within [-180, 180] degrees";
  }
  if (!(finite(origin_alt_m) && std::abs(origin_alt_m) < 10000.0)) {
    return "origin altitude must be within +-10 km";
  }
  if (start_time_ns < 0) return "start time must be after 1970";
  if (drive_number < 0 || drive_number > 9999) return "drive number must be in [0, 9999]";
  if (const std::string why = CheckMessage(intrinsics); !why.empty()) return "intrinsics." + why;
  if (intrinsics.width > 8192 || intrinsics.height > 8192) return "image size at most 8192";
  if (!(finite(camera_height_m) && camera_height_m >= 0.5 && camera_height_m <= 5.0)) {
    return "camera height must be in [0.5, 5] m";
  }
  if (supersampling < 1 || supersampling > 4) return "supersampling must be in [1, 4]";
  if (!(finite(sensor_noise_dn) && sensor_noise_dn >= 0.0 && sensor_noise_dn <= 50.0)) {
    return "sensor noise must be in [0, 50] grey levels";
  }
  if (!(finite(exposure_variation) && exposure_variation >= 0.0 && exposure_variation < 1.0)) {
    return "exposure variation must be in [0, 1)";
  }
  if (motion_blur_samples < 1 || motion_blur_samples > 16) {
    return "motion blur samples must be in [1, 16]";
  }
  if (!(finite(exposure_time_s) && exposure_time_s >= 0.0 && exposure_time_s <= 1.0 / fps)) {
    return "exposure time must be in [0, 1/fps] s";
  }
  if (!(finite(body_motion_deg) && body_motion_deg >= 0.0 && body_motion_deg <= 5.0)) {
    return "body motion must be in [0, 5] degrees";
  }
  if (!(finite(tile_length_m) && tile_length_m >= 10.0 && tile_length_m <= 500.0)) {
    return "tile length must be in [10, 500] m";
  }
  if (lidar_azimuth_steps < 16 || lidar_azimuth_steps > 10000) {
    return "lidar azimuth steps must be in [16, 10000]";
  }
  if (!(finite(lidar_max_range_m) && lidar_max_range_m > 1.0 && lidar_max_range_m <= 300.0)) {
    return "lidar range must be in (1, 300] m";
  }
  if (!(finite(pose_jitter_m) && pose_jitter_m >= 0.0 && finite(pose_jitter_rad) &&
        pose_jitter_rad >= 0.0 && finite(pose_drift_m_per_100m) && pose_drift_m_per_100m >= 0.0)) {
    return "pose noise must be finite and non-negative";
  }
  if (png_compression < 0 || png_compression > 9) return "png compression must be in [0, 9]";
  return {};
}

}  // namespace edgecarve::sim
