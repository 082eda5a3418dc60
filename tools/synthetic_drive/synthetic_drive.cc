#include "tools/synthetic_drive/synthetic_drive.h"

#include <algorithm>
#include <cmath>

#include "core/common/error.h"

namespace edgecarve {

std::string SyntheticDriveOptions::Check() const {
  if (!(speed_mps > 0.0) || !(keyframe_rate_hz > 0.0)) return "speed and rate must be > 0";
  if (points_per_keyframe < 0) return "points_per_keyframe must be >= 0";
  if (min_views < 1 || max_views < min_views) return "need 1 <= min_views <= max_views";
  if (!(max_range_m > min_range_m) || !(min_range_m > 0.0)) return "need 0 < min_range < max_range";
  if (!(street_half_width_m > 1.0) || !(facade_height_m > 0.0)) return "bad street geometry";
  if (!(noise_m >= 0.0) || !(curve_wavelength_m > 0.0)) return "bad noise or curve";
  if (!(free_space_fraction >= 0.0 && free_space_fraction <= 1.0)) return "bad free_space_fraction";
  return "";
}

SyntheticDrive::SyntheticDrive(const SyntheticDriveOptions& options)
    : options_(options), rng_(options.seed) {
  const std::string problem = options_.Check();
  if (!problem.empty()) throw InputError("SyntheticDriveOptions", problem);
}

Eigen::Vector3d SyntheticDrive::PathPoint(double s) const {
  const double k = 2.0 * M_PI / options_.curve_wavelength_m;
  return {s, options_.curve_amplitude_m * std::sin(k * s), 0.0};
}

Eigen::Vector3d SyntheticDrive::PathTangent(double s) const {
  const double k = 2.0 * M_PI / options_.curve_wavelength_m;
  return Eigen::Vector3d(1.0, options_.curve_amplitude_m * k * std::cos(k * s), 0.0).normalized();
}

Eigen::Vector3d SyntheticDrive::SurfacePoint(double s_cam) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double s = s_cam + options_.min_range_m +
                   unit(rng_) * (options_.max_range_m - options_.min_range_m) * 0.9;
  const Eigen::Vector3d base = PathPoint(s);
  const Eigen::Vector3d t = PathTangent(s);
  const Eigen::Vector3d n(-t.y(), t.x(), 0.0);
  const Eigen::Vector3d up(0.0, 0.0, 1.0);
  const double w = options_.street_half_width_m + 1.5 * std::sin(s / 37.0);
  const double kind = unit(rng_);
  Eigen::Vector3d p;
  if (kind < options_.free_space_fraction) {
    p = base + (unit(rng_) * 2.0 - 1.0) * 0.8 * w * n + up * (0.3 + unit(rng_) * 6.0);
  } else if (kind < 0.35) {  // road
    p = base + (unit(rng_) * 2.0 - 1.0) * w * n;
  } else if (kind < 0.92) {  // facades, recessed windows on a 4 m x 3 m raster
    const double side = unit(rng_) < 0.5 ? -1.0 : 1.0;
    const double z = unit(rng_) * options_.facade_height_m;
    const bool window = std::fmod(s + 1000.0, 4.0) < 2.0 && std::fmod(z, 3.0) > 1.0;
    p = base + side * (w + (window ? 0.3 : 0.0)) * n + up * z;
  } else {  // poles every 25 m on both kerbs, radius 0.15 m
    const double pole_s = std::floor(s / 25.0) * 25.0;
    const double side = std::fmod(pole_s, 50.0) == 0.0 ? 1.0 : -1.0;
    const Eigen::Vector3d pb = PathPoint(pole_s);
    const Eigen::Vector3d pt = PathTangent(pole_s);
    const Eigen::Vector3d pn(-pt.y(), pt.x(), 0.0);
    const double a = unit(rng_) * 2.0 * M_PI;
    p = pb + side * (w - 1.0) * pn + 0.15 * (std::cos(a) * pt + std::sin(a) * pn) +
        up * unit(rng_) * 5.0;
  }
  std::normal_distribution<double> noise(0.0, options_.noise_m);
  return p + Eigen::Vector3d(noise(rng_), noise(rng_), noise(rng_));
}

MapUpdate SyntheticDrive::Next() {
  MapUpdate update;
  const double step = options_.speed_mps / options_.keyframe_rate_hz;
  const double s_cam = static_cast<double>(frame_) * step;
  distance_m_ = s_cam;
  MapCamera cam;
  cam.id = frame_;
  cam.time_ns =
      static_cast<TimestampNs>(static_cast<double>(frame_) * 1e9 / options_.keyframe_rate_hz);
  const Eigen::Vector3d t = PathTangent(s_cam);
  Eigen::Matrix3d r;
  // Camera axes: z forward (path tangent), x right, y down.
  const Eigen::Vector3d z = t;
  const Eigen::Vector3d y(0.0, 0.0, -1.0);
  r.col(0) = y.cross(z);
  r.col(1) = y;
  r.col(2) = z;
  cam.world_from_camera = Rigid3d::Identity();
  cam.world_from_camera.linear() = r;
  cam.world_from_camera.translation() =
      PathPoint(s_cam) + Eigen::Vector3d(0.0, 0.0, options_.camera_height_m);
  update.cameras.push_back(cam);
  std::uniform_int_distribution<int> views(options_.min_views, options_.max_views);
  for (int k = 0; k < options_.points_per_keyframe; ++k) {
    MapPoint p;
    p.id = next_point_++;
    p.point_in_world = SurfacePoint(s_cam);
    const int n = std::min<int>(views(rng_), static_cast<int>(frame_) + 1);
    for (int v = n - 1; v >= 0; --v) p.seen_by.push_back(frame_ - static_cast<std::uint64_t>(v));
    update.points.push_back(std::move(p));
  }
  ++frame_;
  return update;
}

}  // namespace edgecarve
