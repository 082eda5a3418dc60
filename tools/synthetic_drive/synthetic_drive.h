// Procedural back-end input: a camera driving along a gently curving street
// (road plane, two facades with recesses, poles) and points sampled on that
// geometry ahead of the cameras, each seen by the last few keyframes. For
// tests, benchmarks and memory runs without images.
#pragma once

#include <cstdint>
#include <random>
#include <string>

#include "core/common/map_input.h"

namespace edgecarve {

struct SyntheticDriveOptions {
  double speed_mps = 10.0;         // vehicle speed (m/s)
  double keyframe_rate_hz = 10.0;  // one camera per keyframe (Hz)
  int points_per_keyframe = 1200;  // new points per update
  int min_views = 5;               // cameras per point, uniform in [min, max]
  int max_views = 10;
  double max_range_m = 40.0;         // points at most this far ahead (m)
  double min_range_m = 3.0;          // and at least this far (m)
  double camera_height_m = 1.65;     // above the road (m)
  double street_half_width_m = 9.0;  // facade offset from the path (m)
  double facade_height_m = 12.0;     // (m)
  double noise_m = 0.02;             // isotropic Gaussian point noise (m)
  double curve_amplitude_m = 30.0;   // lateral path wiggle (m)
  double curve_wavelength_m = 600.0;
  double free_space_fraction = 0.0;  // share of outliers floating in the street
  std::uint32_t seed = 1;
  std::string Check() const;
};

class SyntheticDrive {
 public:
  explicit SyntheticDrive(const SyntheticDriveOptions& options);
  // The next keyframe: one new camera and its new points.
  MapUpdate Next();
  double distance_m() const { return distance_m_; }

 private:
  Eigen::Vector3d PathPoint(double s) const;
  Eigen::Vector3d PathTangent(double s) const;
  Eigen::Vector3d SurfacePoint(double s_cam);

  SyntheticDriveOptions options_;
  std::mt19937_64 rng_;
  std::uint64_t frame_ = 0;
  PointId next_point_ = 1;
  double distance_m_ = 0.0;
};

}  // namespace edgecarve
