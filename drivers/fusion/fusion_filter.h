// Vehicle pose from GNSS/INS fixes and CAN odometry: an extended Kalman
// filter on the ground-plane state [x, y, yaw, gyro bias, speed scale],
// driven by speed and yaw rate (dead reckoning) and corrected by fixes,
// plus a small filter on [altitude, road grade] for z and pitch. Roll,
// pitch and altitude come straight from an INS when one is mapped.
//
// Measurements may arrive slightly out of order (different buses, receiver
// latency): they wait in a reorder window and are processed in time order,
// so poses lag real time by that window. The output is a pose stream on a
// fixed time grid (output_rate_hz), dead-reckoned between fixes and across
// outages up to max_dead_reckoning_ns.
//
// Rejected and counted: non-finite values, implausible speed/yaw rate,
// measurements older than the filter time ("time going backwards"), fixes
// failing the innovation gate ("jumps"; after max_consecutive_rejections the
// filter re-anchors on the fix instead of diverging).
//
// Not thread-safe: owned by the fused source's thread.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <variant>

#include "core/common/geo.h"
#include "drivers/can/can_odometry.h"
#include "drivers/gnss/enu_frame.h"
#include "drivers/gnss/gnss_fix.h"
#include "drivers/interface/pose_source.h"

namespace edgecarve {

struct FusionOptions {
  double output_rate_hz = 100.0;                      // pose samples per second, >= 50
  DurationNs reorder_window_ns = 100'000'000;         // measurement hold-back for sorting, ns
  DurationNs max_dead_reckoning_ns = 10'000'000'000;  // no output after this long without fixes
  DurationNs max_odometry_age_ns = 300'000'000;       // odometry older than this is stale
  GeoOrigin origin;                                   // invalid = first accepted fix
  FixQuality min_quality = FixQuality::kGps;          // weaker fixes are ignored
  Eigen::Vector3d antenna_in_vehicle = Eigen::Vector3d::Zero();  // GNSS antenna lever arm, m

  // Noise model (1-sigma).
  double speed_noise_mps = 0.05;             // per CAN speed sample
  double yaw_rate_noise_radps = 0.005;       // per CAN yaw-rate sample
  double odometry_rate_hz = 100.0;           // nominal CAN rate, scales the two above
  double position_walk_m_per_sqrt_s = 0.02;  // unmodelled motion (slip, bumps)
  double gyro_bias_walk_radps_per_sqrt_s = 2e-4;
  double speed_scale_walk_per_sqrt_s = 2e-4;
  double initial_gyro_bias_sigma_radps = 0.01;
  double initial_speed_scale_sigma = 0.02;
  double course_noise_rad = 0.01;         // GNSS course over ground
  double min_speed_for_course_mps = 3.0;  // course is noise below this
  double heading_noise_rad = 0.005;       // HDT or INS yaw
  double ins_position_sigma_m = 0.05;     // when the INS gives none
  double vertical_sigma_factor = 2.0;     // vertical sigma = factor * horizontal
  double grade_walk_per_sqrt_m = 0.002;   // road grade change per sqrt(metre)

  // Plausibility and gating.
  double max_speed_mps = 90.0;
  double max_yaw_rate_radps = 2.5;
  double gate_chi2 = 36.0;  // position innovation gate (2 dof, ~6 sigma)
  double gate_min_m = 0.5;  // never gate tighter than this distance
  int max_consecutive_rejections = 5;

  void Check() const;  // throws OptionError
};

struct FusionCounters {
  std::uint64_t fixes_used = 0;
  std::uint64_t odometry_used = 0;
  std::uint64_t ins_used = 0;
  std::uint64_t rejected_nan = 0;
  std::uint64_t rejected_implausible = 0;
  std::uint64_t rejected_backwards = 0;
  std::uint64_t rejected_jumps = 0;
  std::uint64_t rejected_quality = 0;
  std::uint64_t reanchors = 0;
  std::uint64_t outputs = 0;
  std::uint64_t dead_reckoning_limit = 0;  // outages longer than max_dead_reckoning_ns
};

class FusionFilter {
 public:
  explicit FusionFilter(const FusionOptions& options);

  void AddOdometry(const OdometryMeasurement& m);
  void AddFix(const GnssFix& fix);
  void AddIns(const InsMeasurement& m);
  // Processes everything still held in the reorder window (end of input).
  void Flush();

  // Pose samples ready so far, in time order.
  bool PopOutput(PoseSample* sample);
  std::size_t PendingOutputs() const { return outputs_.size(); }

  bool Initialized() const { return initialized_; }
  std::optional<GeoOrigin> Origin() const;
  const FusionCounters& Counters() const { return counters_; }
  // Current estimates, for status and tests.
  double GyroBias() const { return x_(3); }
  double SpeedScale() const { return x_(4); }

 private:
  using Measurement = std::variant<OdometryMeasurement, GnssFix, InsMeasurement>;
  using Vec5 = Eigen::Matrix<double, 5, 1>;
  using Mat5 = Eigen::Matrix<double, 5, 5>;

  void Enqueue(TimestampNs t, Measurement m);
  void Release(TimestampNs up_to);
  void Process(TimestampNs t, const Measurement& m);
  bool ProcessOdometry(const OdometryMeasurement& m);  // false when rejected
  void ProcessPosition(TimestampNs t, const Eigen::Vector3d& enu, double sigma_h, bool has_height,
                       double yaw_meas, double yaw_sigma, bool from_ins);
  void PredictTo(TimestampNs t);
  void Step(double dt);
  void EmitUpTo(TimestampNs t);
  void Initialize(TimestampNs t, const Eigen::Vector3d& enu, double yaw, double sigma_h);
  void UpdateYaw(double yaw_meas, double sigma);
  Eigen::Vector2d AntennaOffset(double yaw) const;

  FusionOptions options_;
  FusionCounters counters_;
  EnuFrame enu_;
  std::multimap<TimestampNs, Measurement> pending_;
  TimestampNs newest_seen_ = 0;
  std::deque<PoseSample> outputs_;

  bool initialized_ = false;
  TimestampNs time_ = 0;         // filter time
  TimestampNs next_output_ = 0;  // next grid time
  DurationNs output_period_ = 0;
  Vec5 x_ = Vec5::Zero();
  Mat5 p_ = Mat5::Identity();
  double z_ = 0, grade_ = 0;  // altitude filter
  Eigen::Matrix2d pz_ = Eigen::Matrix2d::Identity();
  bool have_height_ = false;
  double speed_ = 0, yaw_rate_ = 0;  // latest odometry (control input)
  TimestampNs speed_time_ = 0, yaw_rate_time_ = 0;
  TimestampNs last_fix_time_ = 0;
  bool dead_reckoning_exceeded_ = false;
  int consecutive_rejections_ = 0;
  double ins_roll_ = 0, ins_pitch_ = 0;
  TimestampNs ins_attitude_time_ = 0;
  bool have_ins_attitude_ = false;
  // Waiting for a heading before the first output.
  std::optional<std::pair<TimestampNs, Eigen::Vector3d>> first_fix_;
};

}  // namespace edgecarve
