// Vehicle motion along the path and its OXTS records.
//
// The IMU moves along the path at constant speed, at imu_height above the
// road, with a small roll/pitch body oscillation. The world frame is local
// ENU anchored at the first IMU position: it is the reader's frame, because
// the reader anchors GeographicLib::LocalCartesian at the first OXTS record,
// which is LocalCartesian(origin).Reverse(0, 0, imu_height). Both anchors
// share latitude and longitude, so their ENU axes coincide and the frames
// differ by the height shift alone (checked to nanometres in the tests).
#pragma once

#include <memory>

#include "core/common/geo.h"
#include "core/common/pose.h"
#include "drivers/replay/oxts.h"
#include "tools/sim/path.h"
#include "tools/sim/sim_options.h"

namespace edgecarve::sim {

class Trajectory {
 public:
  Trajectory(const SimOptions& options, Path* path, double imu_height_m);
  ~Trajectory();

  // Exact world_from_imu at tau seconds after the start.
  Rigid3d WorldFromImu(double tau);
  double ArcLength(double tau) const { return speed_ * tau; }
  // The true OXTS record at tau, every field as printed (see FormatOxts).
  OxtsRecord TrueRecord(double tau, TimestampNs time_ns);
  // The record written for frame k: the truth plus the configured pose
  // noise; record 0 is always exact.
  OxtsRecord NoisyRecord(const OxtsRecord& truth, int k, double tau);
  // world_from_imu as the reader computes it from a record: R = Rz(yaw)
  // Ry(pitch) Rx(roll), t = LocalCartesian(first record).Forward(lat, lon, alt).
  Rigid3d ReaderWorldFromImu(const OxtsRecord& record) const;
  // The reader's world origin (the first record's lat, lon, alt).
  GeoOrigin ReaderOrigin() const;
  // world point -> scene-frame point through the geodetic chain, for the frame check.
  Eigen::Vector3d ReaderFromWorld(const Eigen::Vector3d& point_in_world) const;

 private:
  struct Geo;
  void BodyAngles(double tau, double* roll, double* pitch) const;
  Eigen::Matrix3d Rotation(double tau);

  Path* path_;
  double speed_;
  double imu_height_;
  double body_amplitude_;
  double phase_roll_, phase_pitch_;
  double jitter_m_, jitter_rad_, drift_per_m_, drift_direction_;
  std::uint64_t seed_;
  std::unique_ptr<Geo> geo_;
};

// One OXTS line: 25 doubles with 17 significant digits and 5 integers.
std::string FormatOxts(const OxtsRecord& record);
// Round trip of every field through FormatOxts' text.
OxtsRecord PrintedOxts(const OxtsRecord& record);

}  // namespace edgecarve::sim
