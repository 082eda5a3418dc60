#include "tools/sim/trajectory.h"

#include <GeographicLib/LocalCartesian.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "tools/sim/random.h"

namespace edgecarve::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kGravity = 9.80665;      // m/s^2
constexpr double kDerivativeStep = 1e-3;  // s, central differences of the attitude

// OXTS keeps each axis of a vector in its own field.
void SetAxes(const Eigen::Vector3d& v, double* x, double* y, double* z) {
  *x = v.x();
  *y = v.y();
  *z = v.z();
}

std::string Number(double v) {
  char buffer[40];
  std::snprintf(buffer, sizeof(buffer), "%.17g", v);
  return buffer;
}

}  // namespace

struct Trajectory::Geo {
  GeographicLib::LocalCartesian origin;  // the road under the first IMU position
  GeographicLib::LocalCartesian first;   // the reader's anchor
  double first_lat = 0, first_lon = 0, first_alt = 0;
};

Trajectory::Trajectory(const SimOptions& options, Path* path, double imu_height_m)
    : path_(path),
      speed_(options.speed_mps),
      imu_height_(imu_height_m),
      body_amplitude_(options.body_motion_deg * kPi / 180.0),
      jitter_m_(options.pose_jitter_m),
      jitter_rad_(options.pose_jitter_rad),
      drift_per_m_(options.pose_drift_m_per_100m / 100.0),
      seed_(options.seed),
      geo_(std::make_unique<Geo>()) {
  Rng rng(HashCombine(options.seed, 0x7a3c));
  phase_roll_ = rng.Uniform(0.0, 2.0 * kPi);
  phase_pitch_ = rng.Uniform(0.0, 2.0 * kPi);
  drift_direction_ = rng.Uniform(0.0, 2.0 * kPi);
  geo_->origin.Reset(options.origin_lat_deg, options.origin_lon_deg, options.origin_alt_m);
  double lat = 0, lon = 0, alt = 0;
  geo_->origin.Reverse(0.0, 0.0, imu_height_m, lat, lon, alt);
  // The reader parses the printed numbers; anchor at exactly those.
  geo_->first_lat = std::strtod(Number(lat).c_str(), nullptr);
  geo_->first_lon = std::strtod(Number(lon).c_str(), nullptr);
  geo_->first_alt = std::strtod(Number(alt).c_str(), nullptr);
  geo_->first.Reset(geo_->first_lat, geo_->first_lon, geo_->first_alt);
}

Trajectory::~Trajectory() = default;

void Trajectory::BodyAngles(double tau, double* roll, double* pitch) const {
  *roll = body_amplitude_ * 0.6 * std::sin(2.0 * kPi * 0.37 * tau + phase_roll_);
  *pitch = body_amplitude_ * std::sin(2.0 * kPi * 0.53 * tau + phase_pitch_);
}

Eigen::Matrix3d Trajectory::Rotation(double tau) {
  double roll = 0, pitch = 0;
  BodyAngles(tau, &roll, &pitch);
  return RotationFromRollPitchYaw(roll, pitch, path_->At(ArcLength(tau)).heading);
}

Rigid3d Trajectory::WorldFromImu(double tau) {
  Rigid3d pose = Rigid3d::Identity();
  const PathPoint p = path_->At(ArcLength(tau));
  pose.linear() = Rotation(tau);
  pose.translation() = Eigen::Vector3d(p.position.x(), p.position.y(), 0.0);
  return pose;
}

OxtsRecord Trajectory::TrueRecord(double tau, TimestampNs time_ns) {
  const PathPoint p = path_->At(ArcLength(tau));
  OxtsRecord r;
  r.time_ns = time_ns;
  geo_->origin.Reverse(p.position.x(), p.position.y(), imu_height_, r.lat_deg, r.lon_deg, r.alt_m);
  BodyAngles(tau, &r.roll, &r.pitch);
  // Headings are kept in (-pi, pi] as the devkit documents.
  r.yaw = std::remainder(p.heading, 2.0 * kPi);

  const Eigen::Matrix3d rotation = RotationFromRollPitchYaw(r.roll, r.pitch, r.yaw);
  const Eigen::Matrix3d level = RotationFromRollPitchYaw(0.0, 0.0, r.yaw);
  const Eigen::Vector3d velocity(speed_ * std::cos(p.heading), speed_ * std::sin(p.heading), 0.0);
  r.vn = velocity.y();
  r.ve = velocity.x();
  SetAxes(level.transpose() * velocity, &r.vf, &r.vl, &r.vu);
  // Specific force: centripetal acceleration plus the reaction to gravity.
  const Eigen::Vector3d accel = speed_ * speed_ * p.curvature *
                                Eigen::Vector3d(-std::sin(p.heading), std::cos(p.heading), 0.0);
  const Eigen::Vector3d force = accel + Eigen::Vector3d(0, 0, kGravity);
  SetAxes(rotation.transpose() * force, &r.ax, &r.ay, &r.az);
  SetAxes(level.transpose() * force, &r.af, &r.al, &r.au);
  const Eigen::AngleAxisd delta(Rotation(tau + kDerivativeStep) *
                                Rotation(tau - kDerivativeStep).transpose());
  const Eigen::Vector3d omega_world = delta.axis() * delta.angle() / (2.0 * kDerivativeStep);
  SetAxes(rotation.transpose() * omega_world, &r.wx, &r.wy, &r.wz);
  SetAxes(level.transpose() * omega_world, &r.wf, &r.wl, &r.wu);
  r.pos_accuracy = 0.02 + jitter_m_;
  r.vel_accuracy = 0.01;
  r.navstat = 4;
  r.numsats = 11;
  r.posmode = 5;
  r.velmode = 5;
  r.orimode = 6;
  return PrintedOxts(r);
}

OxtsRecord Trajectory::NoisyRecord(const OxtsRecord& truth, int k, double tau) {
  if (k == 0 || (jitter_m_ == 0.0 && jitter_rad_ == 0.0 && drift_per_m_ == 0.0)) return truth;
  Rng rng(HashCombine(seed_, 0x1000000ull + static_cast<std::uint64_t>(k)));
  double east = 0, north = 0, up = 0;
  geo_->origin.Forward(truth.lat_deg, truth.lon_deg, truth.alt_m, east, north, up);
  const double drift = drift_per_m_ * ArcLength(tau);
  east += drift * std::cos(drift_direction_) + jitter_m_ * rng.Normal();
  north += drift * std::sin(drift_direction_) + jitter_m_ * rng.Normal();
  OxtsRecord noisy = truth;
  geo_->origin.Reverse(east, north, up, noisy.lat_deg, noisy.lon_deg, noisy.alt_m);
  noisy.yaw = std::remainder(truth.yaw + jitter_rad_ * rng.Normal(), 2.0 * kPi);
  return PrintedOxts(noisy);
}

Rigid3d Trajectory::ReaderWorldFromImu(const OxtsRecord& record) const {
  Rigid3d pose = Rigid3d::Identity();
  pose.linear() = RotationFromRollPitchYaw(record.roll, record.pitch, record.yaw);
  double x = 0, y = 0, z = 0;
  geo_->first.Forward(record.lat_deg, record.lon_deg, record.alt_m, x, y, z);
  pose.translation() = Eigen::Vector3d(x, y, z);
  return pose;
}

GeoOrigin Trajectory::ReaderOrigin() const {
  GeoOrigin origin;
  origin.latitude_deg = geo_->first_lat;
  origin.longitude_deg = geo_->first_lon;
  origin.altitude_m = geo_->first_alt;
  origin.valid = true;
  return origin;
}

Eigen::Vector3d Trajectory::ReaderFromWorld(const Eigen::Vector3d& point_in_world) const {
  double lat = 0, lon = 0, alt = 0;
  geo_->origin.Reverse(point_in_world.x(), point_in_world.y(), point_in_world.z() + imu_height_,
                       lat, lon, alt);
  double x = 0, y = 0, z = 0;
  geo_->first.Forward(lat, lon, alt, x, y, z);
  return {x, y, z};
}

std::string FormatOxts(const OxtsRecord& r) {
  const double values[25] = {
      r.lat_deg, r.lon_deg, r.alt_m, r.roll, r.pitch, r.yaw,          r.vn,          r.ve, r.vf,
      r.vl,      r.vu,      r.ax,    r.ay,   r.az,    r.af,           r.al,          r.au, r.wx,
      r.wy,      r.wz,      r.wf,    r.wl,   r.wu,    r.pos_accuracy, r.vel_accuracy};
  std::string line;
  for (const double v : values) {
    line += Number(v);
    line += ' ';
  }
  line += std::to_string(r.navstat) + ' ' + std::to_string(r.numsats) + ' ' +
          std::to_string(r.posmode) + ' ' + std::to_string(r.velmode) + ' ' +
          std::to_string(r.orimode);
  return line;
}

OxtsRecord PrintedOxts(const OxtsRecord& record) {
  std::istringstream in(FormatOxts(record));
  OxtsRecord r = record;
  double* fields[25] = {&r.lat_deg, &r.lon_deg, &r.alt_m, &r.roll,         &r.pitch,
                        &r.yaw,     &r.vn,      &r.ve,    &r.vf,           &r.vl,
                        &r.vu,      &r.ax,      &r.ay,    &r.az,           &r.af,
                        &r.al,      &r.au,      &r.wx,    &r.wy,           &r.wz,
                        &r.wf,      &r.wl,      &r.wu,    &r.pos_accuracy, &r.vel_accuracy};
  std::string token;
  for (double* field : fields) {
    in >> token;
    *field = std::strtod(token.c_str(), nullptr);
  }
  return r;
}

}  // namespace edgecarve::sim
