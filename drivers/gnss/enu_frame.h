// Local ENU frame (x east, y north, z up, metres) anchored at a geodetic
// origin, through GeographicLib::LocalCartesian on WGS84. Heights are
// ellipsoidal: from NMEA use GnssFix::EllipsoidalHeight().
#pragma once

#include <Eigen/Core>

#include <memory>

#include "core/common/geo.h"

namespace edgecarve {

class EnuFrame {
 public:
  EnuFrame();  // unanchored until Anchor()
  explicit EnuFrame(const GeoOrigin& origin);
  ~EnuFrame();
  EnuFrame(EnuFrame&&) noexcept;
  EnuFrame& operator=(EnuFrame&&) noexcept;

  bool Anchored() const { return origin_.valid; }
  void Anchor(double latitude_deg, double longitude_deg, double height_m);
  const GeoOrigin& Origin() const { return origin_; }

  // Requires Anchored().
  Eigen::Vector3d Forward(double latitude_deg, double longitude_deg, double height_m) const;
  void Reverse(const Eigen::Vector3d& enu, double* latitude_deg, double* longitude_deg,
               double* height_m) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  GeoOrigin origin_;
};

// ENU yaw (0 = east, counter-clockwise) from a compass heading or course
// (0 = north, clockwise), both in degrees -> radians, wrapped to (-pi, pi].
double EnuYawFromHeadingDeg(double heading_deg);
double WrapAngle(double radians);

}  // namespace edgecarve
