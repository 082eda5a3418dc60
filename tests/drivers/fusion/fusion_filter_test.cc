// FusionFilter on synthetic drives: straight line and circle with exact
// odometry, bad measurements (NaN, implausible, backwards, jumps), the
// dead-reckoning limit, an INS-only configuration.
#include "drivers/fusion/fusion_filter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/common/options.h"

namespace edgecarve {
namespace {

const GeoOrigin kOrigin{49.0, 8.4, 110.0, true};
constexpr TimestampNs kT0 = 1'700'000'000LL * kNanosPerSecond;

// A vehicle on a circle of radius r at speed v, starting at the origin heading east.
struct Circle {
  double v = 10.0, r = 50.0;
  Eigen::Vector2d Position(double t) const {
    const double a = v * t / r;
    return {r * std::sin(a), r * (1 - std::cos(a))};
  }
  double Yaw(double t) const { return v * t / r; }
  double YawRate() const { return v / r; }
};

GnssFix FixAt(const EnuFrame& enu, TimestampNs t, const Eigen::Vector2d& p, double course_yaw) {
  GnssFix f;
  f.time_ns = t;
  double h;
  enu.Reverse(Eigen::Vector3d(p.x(), p.y(), 0.0), &f.latitude_deg, &f.longitude_deg, &h);
  f.altitude_msl_m = h;
  f.geoid_separation_m = 0;
  f.quality = FixQuality::kRtkFixed;
  f.horizontal_sigma_m = 0.02;
  f.speed_mps = 10.0;
  f.course_deg = 90.0 - course_yaw * 180 / M_PI;
  return f;
}

class FusionFilterTest : public ::testing::Test {
 protected:
  FusionFilterTest() { options_.origin = kOrigin; }
  // Feeds `seconds` of the circle: odometry at 100 Hz, fixes at 5 Hz except
  // inside [gap_from, gap_to).
  std::vector<PoseSample> Drive(FusionFilter& f, double seconds, double gap_from = 1e9,
                                double gap_to = 1e9) {
    std::vector<PoseSample> out;
    for (int k = 0; k <= static_cast<int>(seconds * 100); ++k) {
      const double t = k * 0.01;
      const TimestampNs tn = kT0 + k * 10 * kNanosPerMilli;
      f.AddOdometry({tn, circle_.v, circle_.YawRate()});
      if (k % 20 == 0 && !(t >= gap_from && t < gap_to)) {
        f.AddFix(FixAt(enu_, tn, circle_.Position(t), circle_.Yaw(t)));
      }
      PoseSample s;
      while (f.PopOutput(&s)) out.push_back(s);
    }
    f.Flush();
    PoseSample s;
    while (f.PopOutput(&s)) out.push_back(s);
    return out;
  }
  double MaxError(const std::vector<PoseSample>& poses) const {
    double m = 0;
    for (const auto& p : poses) {
      const double t = NanosToSeconds(p.time_ns - kT0);
      m = std::max(m, (p.world_from_vehicle.translation().head<2>() - circle_.Position(t)).norm());
    }
    return m;
  }

  FusionOptions options_;
  EnuFrame enu_{kOrigin};
  Circle circle_;
};

TEST_F(FusionFilterTest, CircleAt100HzWithOutage) {
  FusionFilter f(options_);
  const auto poses = Drive(f, 20.0, 8.0, 13.0);
  ASSERT_TRUE(f.Initialized());
  ASSERT_GT(poses.size(), 1900u);
  for (std::size_t i = 1; i < poses.size(); ++i) {
    ASSERT_EQ(poses[i].time_ns - poses[i - 1].time_ns, 10 * kNanosPerMilli);
  }
  EXPECT_LT(MaxError(poses), 0.05);
  EXPECT_EQ(f.Counters().rejected_jumps, 0u);
  EXPECT_GT(f.Counters().fixes_used, 70u);
  EXPECT_NEAR(f.SpeedScale(), 1.0, 0.01);
}

TEST_F(FusionFilterTest, BadMeasurementsRejectedAndCounted) {
  FusionFilter f(options_);
  Drive(f, 2.0);
  const TimestampNs t = kT0 + 2'010 * kNanosPerMilli;
  const double nan = std::nan("");
  f.AddOdometry({t, nan, nan});
  f.AddOdometry({t, std::numeric_limits<double>::infinity(), nan});
  f.AddOdometry({t, 500.0, 0.0});  // 1800 km/h
  f.AddOdometry({t, 10.0, 40.0});  // 40 rad/s
  GnssFix bad = FixAt(enu_, t, circle_.Position(2.01), 0);
  bad.latitude_deg = nan;
  f.AddFix(bad);
  GnssFix none = FixAt(enu_, t, circle_.Position(2.01), 0);
  none.quality = FixQuality::kNone;
  f.AddFix(none);
  f.Flush();
  // Far in the past: time going backwards.
  f.AddOdometry({kT0, 10.0, 0.2});
  EXPECT_EQ(f.Counters().rejected_nan, 3u);
  EXPECT_EQ(f.Counters().rejected_implausible, 2u);
  EXPECT_EQ(f.Counters().rejected_quality, 1u);
  EXPECT_EQ(f.Counters().rejected_backwards, 1u);
}

TEST_F(FusionFilterTest, SingleJumpRejectedPersistentOffsetReanchors) {
  FusionFilter f(options_);
  Drive(f, 3.0);
  PoseSample s;
  // One fix 20 m off: rejected, the trajectory is unaffected.
  TimestampNs t = kT0 + 3'000 * kNanosPerMilli;
  auto odo_until = [&](TimestampNs until) {
    for (; t < until; t += 10 * kNanosPerMilli) {
      f.AddOdometry({t, circle_.v, circle_.YawRate()});
    }
  };
  odo_until(kT0 + 3'200 * kNanosPerMilli);
  f.AddFix(FixAt(enu_, t, circle_.Position(NanosToSeconds(t - kT0)) + Eigen::Vector2d(20, 0), 0));
  odo_until(kT0 + 3'400 * kNanosPerMilli);
  EXPECT_EQ(f.Counters().rejected_jumps, 1u);
  // Then the antenna really is elsewhere (a re-surveyed base, a teleport in
  // a simulator): after max_consecutive_rejections the filter follows.
  for (int i = 0; i < 6; ++i) {
    f.AddFix(FixAt(enu_, t, circle_.Position(NanosToSeconds(t - kT0)) + Eigen::Vector2d(0, 30),
                   circle_.Yaw(NanosToSeconds(t - kT0))));
    odo_until(t + 200 * kNanosPerMilli);
  }
  f.Flush();
  EXPECT_EQ(f.Counters().reanchors, 1u);
  PoseSample last;
  while (f.PopOutput(&s)) last = s;
  const Eigen::Vector2d want =
      circle_.Position(NanosToSeconds(last.time_ns - kT0)) + Eigen::Vector2d(0, 30);
  EXPECT_LT((last.world_from_vehicle.translation().head<2>() - want).norm(), 0.5);
}

TEST_F(FusionFilterTest, OutputPausesBeyondDeadReckoningLimit) {
  options_.max_dead_reckoning_ns = 2 * kNanosPerSecond;
  FusionFilter f(options_);
  const auto poses = Drive(f, 10.0, 4.0, 9.0);
  EXPECT_EQ(f.Counters().dead_reckoning_limit, 1u);
  for (const auto& p : poses) {
    const double t = NanosToSeconds(p.time_ns - kT0);
    EXPECT_FALSE(t > 6.05 && t < 9.0) << "pose at " << t << " s during a 5 s outage";
  }
  EXPECT_GT(NanosToSeconds(poses.back().time_ns - kT0), 9.5);  // resumed
}

TEST_F(FusionFilterTest, InsOnlyGivesFullAttitude) {
  FusionFilter f(options_);
  for (int k = 0; k <= 200; ++k) {
    const double t = k * 0.01;
    const TimestampNs tn = kT0 + k * 10 * kNanosPerMilli;
    f.AddOdometry({tn, circle_.v, circle_.YawRate()});
    if (k % 5 == 0) {
      InsMeasurement ins;
      ins.time_ns = tn;
      double h;
      const Eigen::Vector2d p = circle_.Position(t);
      enu_.Reverse(Eigen::Vector3d(p.x(), p.y(), 3.0), &ins.latitude_deg, &ins.longitude_deg, &h);
      ins.altitude_m = h;
      ins.roll_rad = 0.02;
      ins.pitch_rad = -0.03;
      ins.yaw_rad = circle_.Yaw(t);
      f.AddIns(ins);
    }
  }
  f.Flush();
  PoseSample s, last;
  int n = 0;
  while (f.PopOutput(&s)) {
    last = s;
    ++n;
  }
  ASSERT_GT(n, 150);
  EXPECT_NEAR(last.world_from_vehicle.translation().z(), 3.0, 0.05);
  const Eigen::Matrix3d want =
      RotationFromRollPitchYaw(0.02, -0.03, circle_.Yaw(NanosToSeconds(last.time_ns - kT0)));
  EXPECT_LT(Eigen::AngleAxisd(want.transpose() * last.world_from_vehicle.linear()).angle(), 0.01);
  EXPECT_GT(f.Counters().ins_used, 30u);
}

TEST(FusionOptionsTest, Check) {
  FusionOptions o;
  EXPECT_EQ(CheckMessage(o), "");
  o.output_rate_hz = 20;
  EXPECT_NE(CheckMessage(o), "");
  o = FusionOptions();
  o.speed_noise_mps = -1;
  EXPECT_NE(CheckMessage(o), "");
}

}  // namespace
}  // namespace edgecarve
