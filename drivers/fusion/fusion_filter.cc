#include "drivers/fusion/fusion_filter.h"

#include <cmath>
#include <utility>
#include <vector>

#include "core/common/log.h"
#include "core/common/options.h"
#include "core/common/pose.h"

namespace edgecarve {
namespace {

constexpr double kDefaultFixSigmaM = 2.5;
constexpr double kStaleOdometryWalkMps = 2.0;  // position walk once odometry is stale
constexpr double kMinInitDistanceM = 5.0;      // fixes this far apart give the first heading
constexpr DurationNs kMaxInitSpanNs = 5 * kNanosPerSecond;
constexpr DurationNs kInsAttitudeMaxAgeNs = kNanosPerSecond;

// Kalman update with the Joseph form, which keeps P symmetric and positive
// over thousands of steps.
template <int M>
void KalmanUpdate(Eigen::Matrix<double, 5, 1>* x, Eigen::Matrix<double, 5, 5>* p,
                  const Eigen::Matrix<double, M, 5>& h, const Eigen::Matrix<double, M, 1>& nu,
                  const Eigen::Matrix<double, M, M>& r) {
  const Eigen::Matrix<double, M, M> s = h * *p * h.transpose() + r;
  const Eigen::Matrix<double, 5, M> k = *p * h.transpose() * s.inverse();
  *x += k * nu;
  const Eigen::Matrix<double, 5, 5> i_kh = Eigen::Matrix<double, 5, 5>::Identity() - k * h;
  *p = i_kh * *p * i_kh.transpose() + k * r * k.transpose();
}

}  // namespace

void FusionOptions::Check() const {
  if (!(output_rate_hz >= 50.0 && output_rate_hz <= 1000.0)) {
    throw BadOption("output_rate_hz", output_rate_hz, "must be in 50..1000");
  }
  if (reorder_window_ns < 0 || reorder_window_ns > 2 * kNanosPerSecond) {
    throw BadOption("reorder_window_ns", reorder_window_ns, "must be in 0..2 s");
  }
  if (max_dead_reckoning_ns <= 0)
    throw BadOption("max_dead_reckoning_ns", max_dead_reckoning_ns, "must be > 0");
  if (max_odometry_age_ns <= 0)
    throw BadOption("max_odometry_age_ns", max_odometry_age_ns, "must be > 0");
  if (origin.valid) {
    CheckSection("origin", origin);
  }
  if (!antenna_in_vehicle.allFinite()) {
    throw BadOption(
        "antenna_in_vehicle",
        std::vector<double>{antenna_in_vehicle.x(), antenna_in_vehicle.y(), antenna_in_vehicle.z()},
        "must be finite");
  }
  // Noise, rate and limit settings, each checked on its own so that the
  // error names the field.
  const std::pair<const char*, double> positive[] = {
      {"speed_noise_mps", speed_noise_mps},
      {"yaw_rate_noise_radps", yaw_rate_noise_radps},
      {"odometry_rate_hz", odometry_rate_hz},
      {"position_walk_m_per_sqrt_s", position_walk_m_per_sqrt_s},
      {"gyro_bias_walk_radps_per_sqrt_s", gyro_bias_walk_radps_per_sqrt_s},
      {"speed_scale_walk_per_sqrt_s", speed_scale_walk_per_sqrt_s},
      {"initial_gyro_bias_sigma_radps", initial_gyro_bias_sigma_radps},
      {"initial_speed_scale_sigma", initial_speed_scale_sigma},
      {"course_noise_rad", course_noise_rad},
      {"heading_noise_rad", heading_noise_rad},
      {"ins_position_sigma_m", ins_position_sigma_m},
      {"vertical_sigma_factor", vertical_sigma_factor},
      {"grade_walk_per_sqrt_m", grade_walk_per_sqrt_m},
      {"max_speed_mps", max_speed_mps},
      {"max_yaw_rate_radps", max_yaw_rate_radps},
      {"gate_chi2", gate_chi2},
  };
  for (const auto& [name, v] : positive) {
    if (!Positive(v)) throw BadOption(name, v, "must be > 0");
  }
  if (!(min_speed_for_course_mps >= 0))
    throw BadOption("min_speed_for_course_mps", min_speed_for_course_mps, "must be >= 0");
  if (!(gate_min_m >= 0)) throw BadOption("gate_min_m", gate_min_m, "must be >= 0");
  if (max_consecutive_rejections < 1)
    throw BadOption("max_consecutive_rejections", max_consecutive_rejections, "must be >= 1");
}

FusionFilter::FusionFilter(const FusionOptions& options)
    : options_(options),
      enu_(options.origin),
      output_period_(static_cast<DurationNs>(std::llround(1e9 / options.output_rate_hz))) {}

std::optional<GeoOrigin> FusionFilter::Origin() const {
  if (!enu_.Anchored()) return std::nullopt;
  return enu_.Origin();
}

void FusionFilter::AddOdometry(const OdometryMeasurement& m) { Enqueue(m.time_ns, m); }
void FusionFilter::AddFix(const GnssFix& fix) { Enqueue(fix.time_ns, fix); }
void FusionFilter::AddIns(const InsMeasurement& m) { Enqueue(m.time_ns, m); }

void FusionFilter::Enqueue(TimestampNs t, Measurement m) {
  // Behind what has already been processed: the state cannot go back.
  if (t < time_) {
    ++counters_.rejected_backwards;
    EC_LOG(kWarning, "fusion") << "measurement at " << FormatCalendarTimestamp(t)
                               << " is older than the filter time "
                               << FormatCalendarTimestamp(time_) << "; rejected";
    return;
  }
  pending_.emplace(t, std::move(m));
  newest_seen_ = std::max(newest_seen_, t);
  Release(newest_seen_ - options_.reorder_window_ns);
}

void FusionFilter::Flush() { Release(newest_seen_); }

void FusionFilter::Release(TimestampNs up_to) {
  while (!pending_.empty() && pending_.begin()->first <= up_to) {
    auto node = pending_.extract(pending_.begin());
    Process(node.key(), node.mapped());
  }
}

bool FusionFilter::PopOutput(PoseSample* sample) {
  if (outputs_.empty()) return false;
  *sample = outputs_.front();
  outputs_.pop_front();
  return true;
}

void FusionFilter::Process(TimestampNs t, const Measurement& m) {
  if (const auto* odo = std::get_if<OdometryMeasurement>(&m)) {
    // A CAN speed or rate sample describes the interval that ends at its
    // timestamp (sensors average over their sampling period), so it drives
    // the prediction up to t rather than the one after it.
    if (ProcessOdometry(*odo) && initialized_) PredictTo(t);
    return;
  }
  if (const auto* fix = std::get_if<GnssFix>(&m)) {
    if (fix->quality == FixQuality::kNone || fix->quality == FixQuality::kDeadReckoning ||
        fix->quality == FixQuality::kManual ||
        (static_cast<int>(fix->quality) < static_cast<int>(options_.min_quality) &&
         fix->quality != FixQuality::kSimulated)) {
      ++counters_.rejected_quality;
      return;
    }
    const double h = fix->EllipsoidalHeight();
    if (!Finite(fix->latitude_deg) || !Finite(fix->longitude_deg) ||
        std::abs(fix->latitude_deg) > 90 || std::abs(fix->longitude_deg) > 180) {
      ++counters_.rejected_nan;
      return;
    }
    const bool has_height = Finite(h);
    if (!enu_.Anchored()) enu_.Anchor(fix->latitude_deg, fix->longitude_deg, has_height ? h : 0.0);
    const Eigen::Vector3d p = enu_.Forward(fix->latitude_deg, fix->longitude_deg,
                                           has_height ? h : enu_.Origin().altitude_m);
    const double sigma = Finite(fix->horizontal_sigma_m) && fix->horizontal_sigma_m > 0
                             ? fix->horizontal_sigma_m
                             : kDefaultFixSigmaM;
    double yaw = GnssFix::kNaN, yaw_sigma = 0;
    if (Finite(fix->heading_deg)) {
      yaw = EnuYawFromHeadingDeg(fix->heading_deg);
      yaw_sigma = options_.heading_noise_rad;
    } else if (Finite(fix->course_deg) && Finite(fix->speed_mps) &&
               fix->speed_mps >= options_.min_speed_for_course_mps &&
               (!initialized_ || speed_ >= options_.min_speed_for_course_mps)) {
      yaw = EnuYawFromHeadingDeg(fix->course_deg);
      yaw_sigma = options_.course_noise_rad;
    }
    ProcessPosition(t, p, sigma, has_height, yaw, yaw_sigma, false);
    return;
  }
  const auto& ins = std::get<InsMeasurement>(m);
  if (!Finite(ins.latitude_deg) || !Finite(ins.longitude_deg) || std::abs(ins.latitude_deg) > 90 ||
      std::abs(ins.longitude_deg) > 180) {
    ++counters_.rejected_nan;
    return;
  }
  const bool has_height = Finite(ins.altitude_m);
  if (!enu_.Anchored()) {
    enu_.Anchor(ins.latitude_deg, ins.longitude_deg, has_height ? ins.altitude_m : 0.0);
  }
  const Eigen::Vector3d p = enu_.Forward(ins.latitude_deg, ins.longitude_deg,
                                         has_height ? ins.altitude_m : enu_.Origin().altitude_m);
  if (Finite(ins.roll_rad) && Finite(ins.pitch_rad)) {
    ins_roll_ = ins.roll_rad;
    ins_pitch_ = ins.pitch_rad;
    ins_attitude_time_ = t;
    have_ins_attitude_ = true;
  }
  ++counters_.ins_used;
  ProcessPosition(t, p, options_.ins_position_sigma_m, has_height, ins.yaw_rad,
                  options_.heading_noise_rad, true);
}

bool FusionFilter::ProcessOdometry(const OdometryMeasurement& m) {
  const bool has_speed = !std::isnan(m.speed_mps), has_rate = !std::isnan(m.yaw_rate_radps);
  if ((!has_speed && !has_rate) || (has_speed && !Finite(m.speed_mps)) ||
      (has_rate && !Finite(m.yaw_rate_radps))) {
    ++counters_.rejected_nan;
    return false;
  }
  if ((has_speed && std::abs(m.speed_mps) > options_.max_speed_mps) ||
      (has_rate && std::abs(m.yaw_rate_radps) > options_.max_yaw_rate_radps)) {
    ++counters_.rejected_implausible;
    EC_LOG(kWarning, "fusion") << "implausible odometry (speed " << m.speed_mps << " m/s, yaw rate "
                               << m.yaw_rate_radps << " rad/s); rejected";
    return false;
  }
  if (has_speed) {
    speed_ = m.speed_mps;
    speed_time_ = m.time_ns;
  }
  if (has_rate) {
    yaw_rate_ = m.yaw_rate_radps;
    yaw_rate_time_ = m.time_ns;
  }
  ++counters_.odometry_used;
  return true;
}

Eigen::Vector2d FusionFilter::AntennaOffset(double yaw) const {
  const double c = std::cos(yaw), s = std::sin(yaw);
  const Eigen::Vector3d& l = options_.antenna_in_vehicle;
  return {c * l.x() - s * l.y(), s * l.x() + c * l.y()};
}

void FusionFilter::Initialize(TimestampNs t, const Eigen::Vector3d& enu, double yaw,
                              double sigma_h) {
  x_ << 0, 0, WrapAngle(yaw), 0, 1;
  x_.head<2>() = enu.head<2>() - AntennaOffset(x_(2));
  p_.setZero();
  p_(0, 0) = p_(1, 1) = sigma_h * sigma_h;
  p_(2, 2) = 0.05 * 0.05;
  p_(3, 3) = options_.initial_gyro_bias_sigma_radps * options_.initial_gyro_bias_sigma_radps;
  p_(4, 4) = options_.initial_speed_scale_sigma * options_.initial_speed_scale_sigma;
  z_ = enu.z() - options_.antenna_in_vehicle.z();
  grade_ = 0;
  const double sv = options_.vertical_sigma_factor * sigma_h;
  pz_ << sv * sv, 0, 0, 0.05 * 0.05;
  time_ = t;
  next_output_ = (t / output_period_ + (t % output_period_ != 0 ? 1 : 0)) * output_period_;
  last_fix_time_ = t;
  initialized_ = true;
  EC_LOG(kInfo, "fusion") << "initialized at " << FormatCalendarTimestamp(t) << ", yaw "
                          << x_(2) * 180 / M_PI << " deg";
}

void FusionFilter::ProcessPosition(TimestampNs t, const Eigen::Vector3d& enu, double sigma_h,
                                   bool has_height, double yaw_meas, double yaw_sigma,
                                   bool from_ins) {
  if (!initialized_) {
    if (Finite(yaw_meas)) {
      Initialize(t, enu, yaw_meas, sigma_h);
      if (!from_ins) ++counters_.fixes_used;
      return;
    }
    // No heading source yet: wait until the vehicle has moved far enough
    // for two fixes to give one.
    if (first_fix_ && t - first_fix_->first <= kMaxInitSpanNs) {
      const Eigen::Vector2d d = (enu - first_fix_->second).head<2>();
      if (d.norm() >= kMinInitDistanceM && speed_ >= 0) {
        Initialize(t, enu, std::atan2(d.y(), d.x()), sigma_h);
        if (!from_ins) ++counters_.fixes_used;
      }
      return;
    }
    first_fix_ = {t, enu};
    return;
  }
  PredictTo(t);

  const double psi = x_(2);
  const Eigen::Vector2d offset = AntennaOffset(psi);
  Eigen::Matrix<double, 2, 5> h = Eigen::Matrix<double, 2, 5>::Zero();
  h(0, 0) = h(1, 1) = 1;
  h(0, 2) = -offset.y();  // d(R(psi) l)/dpsi
  h(1, 2) = offset.x();
  const Eigen::Vector2d nu = enu.head<2>() - (x_.head<2>() + offset);
  const Eigen::Matrix2d r = Eigen::Matrix2d::Identity() * sigma_h * sigma_h;
  const Eigen::Matrix2d s = h * p_ * h.transpose() + r;
  const double d2 = nu.dot(s.ldlt().solve(nu));
  if (d2 > options_.gate_chi2 && nu.norm() > options_.gate_min_m) {
    ++counters_.rejected_jumps;
    ++consecutive_rejections_;
    EC_LOG(kWarning, "fusion") << (from_ins ? "INS" : "GNSS") << " position " << nu.norm()
                               << " m off the prediction (" << std::sqrt(d2)
                               << " sigma); rejected as a jump";
    if (consecutive_rejections_ >= options_.max_consecutive_rejections) {
      // The fixes agree with each other, not with us: trust them.
      x_.head<2>() = enu.head<2>() - offset;
      p_.row(0).setZero();
      p_.row(1).setZero();
      p_.col(0).setZero();
      p_.col(1).setZero();
      p_(0, 0) = p_(1, 1) = sigma_h * sigma_h;
      consecutive_rejections_ = 0;
      ++counters_.reanchors;
      last_fix_time_ = t;
      dead_reckoning_exceeded_ = false;
      EC_LOG(kWarning, "fusion") << "re-anchored on the fixes after repeated rejections";
    }
    return;
  }
  consecutive_rejections_ = 0;
  KalmanUpdate<2>(&x_, &p_, h, nu, r);
  x_(2) = WrapAngle(x_(2));
  if (Finite(yaw_meas)) UpdateYaw(yaw_meas, yaw_sigma);
  if (has_height) {
    const double sv = options_.vertical_sigma_factor * sigma_h;
    const double nz = (enu.z() - options_.antenna_in_vehicle.z()) - z_;
    const double sz = pz_(0, 0) + sv * sv;
    const Eigen::Vector2d k = pz_.col(0) / sz;
    z_ += k(0) * nz;
    grade_ += k(1) * nz;
    pz_ -= k * pz_.row(0);
    have_height_ = true;
  }
  last_fix_time_ = t;
  dead_reckoning_exceeded_ = false;
  if (!from_ins) ++counters_.fixes_used;
}

void FusionFilter::UpdateYaw(double yaw_meas, double sigma) {
  Eigen::Matrix<double, 1, 5> h = Eigen::Matrix<double, 1, 5>::Zero();
  h(0, 2) = 1;
  Eigen::Matrix<double, 1, 1> nu, r;
  nu(0) = WrapAngle(yaw_meas - x_(2));
  r(0) = sigma * sigma;
  if (nu(0) * nu(0) / (p_(2, 2) + r(0)) > options_.gate_chi2) {
    ++counters_.rejected_jumps;
    return;
  }
  KalmanUpdate<1>(&x_, &p_, h, nu, r);
  x_(2) = WrapAngle(x_(2));
}

void FusionFilter::PredictTo(TimestampNs t) {
  if (t <= time_) return;
  while (next_output_ <= t) {
    Step(NanosToSeconds(next_output_ - time_));
    time_ = next_output_;
    next_output_ += output_period_;
    EmitUpTo(time_);
  }
  Step(NanosToSeconds(t - time_));
  time_ = t;
}

void FusionFilter::Step(double dt) {
  if (dt <= 0) return;
  const bool speed_fresh = time_ - speed_time_ <= options_.max_odometry_age_ns;
  const bool rate_fresh = time_ - yaw_rate_time_ <= options_.max_odometry_age_ns;
  const double v = speed_, w = yaw_rate_;
  const double psi = x_(2), bias = x_(3), scale = x_(4);
  const double psi_mid = psi + 0.5 * (w - bias) * dt;
  const double c = std::cos(psi_mid), s = std::sin(psi_mid);
  x_(0) += scale * v * c * dt;
  x_(1) += scale * v * s * dt;
  x_(2) = WrapAngle(psi + (w - bias) * dt);

  Mat5 f = Mat5::Identity();
  f(0, 2) = -scale * v * s * dt;
  f(0, 4) = v * c * dt;
  f(1, 2) = scale * v * c * dt;
  f(1, 4) = v * s * dt;
  f(2, 3) = -dt;
  Mat5 q = Mat5::Zero();
  // Per-sample measurement noise seen as white noise of density sigma^2/rate.
  const double qv = options_.speed_noise_mps * options_.speed_noise_mps / options_.odometry_rate_hz;
  const double qw =
      options_.yaw_rate_noise_radps * options_.yaw_rate_noise_radps / options_.odometry_rate_hz;
  Eigen::Matrix<double, 5, 1> g = Eigen::Matrix<double, 5, 1>::Zero();
  g(0) = scale * c;
  g(1) = scale * s;
  q += g * g.transpose() * qv * dt;
  q(2, 2) += qw * dt;
  const double walk =
      speed_fresh && rate_fresh ? options_.position_walk_m_per_sqrt_s : kStaleOdometryWalkMps;
  q(0, 0) += walk * walk * dt;
  q(1, 1) += walk * walk * dt;
  if (!rate_fresh) q(2, 2) += 0.1 * dt;  // unknown turning
  q(3, 3) +=
      options_.gyro_bias_walk_radps_per_sqrt_s * options_.gyro_bias_walk_radps_per_sqrt_s * dt;
  q(4, 4) += options_.speed_scale_walk_per_sqrt_s * options_.speed_scale_walk_per_sqrt_s * dt;
  p_ = f * p_ * f.transpose() + q;

  const double dist = scale * v * dt;
  z_ += grade_ * dist;
  Eigen::Matrix2d fz;
  fz << 1, dist, 0, 1;
  pz_ = fz * pz_ * fz.transpose();
  pz_(0, 0) += 0.01 * 0.01 * dt;
  pz_(1, 1) += options_.grade_walk_per_sqrt_m * options_.grade_walk_per_sqrt_m * std::abs(dist);
}

void FusionFilter::EmitUpTo(TimestampNs t) {
  if (t - last_fix_time_ > options_.max_dead_reckoning_ns) {
    if (!dead_reckoning_exceeded_) {
      ++counters_.dead_reckoning_limit;
      EC_LOG(kWarning, "fusion") << "no fix for " << NanosToSeconds(t - last_fix_time_)
                                 << " s; pose output paused until the next fix";
    }
    dead_reckoning_exceeded_ = true;
    return;
  }
  double roll = 0, pitch = -std::atan(grade_);
  if (have_ins_attitude_ && t - ins_attitude_time_ <= kInsAttitudeMaxAgeNs) {
    roll = ins_roll_;
    pitch = ins_pitch_;
  }
  PoseSample out;
  out.time_ns = t;
  out.world_from_vehicle = Rigid3d::Identity();
  out.world_from_vehicle.linear() = RotationFromRollPitchYaw(roll, pitch, x_(2));
  out.world_from_vehicle.translation() = Eigen::Vector3d(x_(0), x_(1), have_height_ ? z_ : 0.0);
  out.position_sigma_m = std::sqrt(std::max(p_(0, 0), p_(1, 1)));
  outputs_.push_back(out);
  ++counters_.outputs;
}

}  // namespace edgecarve
