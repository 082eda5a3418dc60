#include "drivers/can/can_odometry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/common/error.h"
#include "core/common/options.h"
#include "tests/drivers/can/can_test_data.h"

namespace edgecarve {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

class CanOdometryTest : public ::testing::Test {
 protected:
  DbcDatabase db_ = DbcDatabase::Load(CanTestData("odometry.dbc"));

  CanFrame Encode(const std::string& message,
                  std::initializer_list<std::pair<const char*, double>> values, TimestampNs t) {
    const DbcMessage* m = db_.FindByName(message);
    CanFrame f;
    f.id = m->id;
    f.extended = m->extended;
    f.len = static_cast<std::uint8_t>(m->dlc);
    f.fd = m->dlc > 8;
    f.time_ns = t;
    for (const auto& [name, v] : values) EncodeSignal(*m->FindSignal(name), v, f.data.data());
    return f;
  }
  static CanOdometryOptions SpeedYaw() {
    CanOdometryOptions o;
    o.dbc_path = "odometry.dbc";
    o.vehicle_speed = {"VehicleDynamics", "VehicleSpeed"};
    o.yaw_rate = {"VehicleDynamics", "YawRate"};
    return o;
  }
};

TEST_F(CanOdometryTest, SpeedAndYawRateInSiUnits) {
  CanOdometryDecoder dec(db_, SpeedYaw());
  const CanDecoded d =
      dec.Decode(Encode("VehicleDynamics", {{"VehicleSpeed", 36.0}, {"YawRate", -12.5}}, 42));
  ASSERT_TRUE(d.odometry.has_value());
  EXPECT_EQ(d.odometry->time_ns, 42);
  EXPECT_NEAR(d.odometry->speed_mps, 10.0, 1e-9);
  EXPECT_NEAR(d.odometry->yaw_rate_radps, -12.5 * kDeg, 1e-9);
  EXPECT_FALSE(d.ins.has_value());

  auto opt = SpeedYaw();
  opt.yaw_rate_clockwise_positive = true;
  opt.vehicle_speed.scale = 1.0;  // explicit scale overrides the unit
  CanOdometryDecoder cw(db_, opt);
  const CanDecoded e =
      cw.Decode(Encode("VehicleDynamics", {{"VehicleSpeed", 36.0}, {"YawRate", -12.5}}, 42));
  EXPECT_NEAR(e.odometry->yaw_rate_radps, 12.5 * kDeg, 1e-9);
  EXPECT_NEAR(e.odometry->speed_mps, 36.0, 1e-9);
}

TEST_F(CanOdometryTest, WheelSpeedsAveraged) {
  CanOdometryOptions o;
  o.dbc_path = "odometry.dbc";
  o.wheel_speed_rl = {"WheelSpeeds", "WheelSpeedRL"};
  o.wheel_speed_rr = {"WheelSpeeds", "WheelSpeedRR"};
  CanOdometryDecoder dec(db_, o);
  const CanDecoded d = dec.Decode(Encode(
      "WheelSpeeds", {{"WheelSpeedFL", 99}, {"WheelSpeedRL", 36.0}, {"WheelSpeedRR", 43.2}}, 1));
  ASSERT_TRUE(d.odometry.has_value());
  EXPECT_NEAR(d.odometry->speed_mps, 11.0, 1e-9);
  EXPECT_TRUE(std::isnan(d.odometry->yaw_rate_radps));
}

TEST_F(CanOdometryTest, InsSolutionAcrossFrames) {
  CanOdometryOptions o;
  o.dbc_path = "odometry.dbc";
  o.ins_latitude = {"InsPosition", "Latitude"};
  o.ins_longitude = {"InsPosition", "Longitude"};
  o.ins_altitude = {"InsAltitude", "Altitude"};
  o.ins_roll = {"InsAttitude", "Roll"};
  o.ins_pitch = {"InsAttitude", "Pitch"};
  o.ins_yaw = {"InsAttitude", "Heading"};
  CanOdometryDecoder dec(db_, o);
  const TimestampNs t = 1'000'000'000;
  EXPECT_FALSE(dec.Decode(Encode("InsAltitude", {{"Altitude", 116.5}}, t)).ins);
  EXPECT_FALSE(dec.Decode(Encode("InsAttitude", {{"Roll", 1.5}, {"Pitch", -2}, {"Heading", 90}},
                                 t + 1'000'000))
                   .ins);
  const CanDecoded d = dec.Decode(
      Encode("InsPosition", {{"Latitude", 49.0112}, {"Longitude", 8.4232}}, t + 2'000'000));
  ASSERT_TRUE(d.ins.has_value());
  EXPECT_NEAR(d.ins->latitude_deg, 49.0112, 1e-7);
  EXPECT_NEAR(d.ins->longitude_deg, 8.4232, 1e-7);
  EXPECT_NEAR(d.ins->altitude_m, 116.5, 1e-3);
  EXPECT_NEAR(d.ins->roll_rad, 1.5 * kDeg, 1e-4);
  EXPECT_NEAR(d.ins->pitch_rad, -2 * kDeg, 1e-4);
  EXPECT_NEAR(d.ins->yaw_rad, 90 * kDeg, 1e-4);
  // Stale fields are not mixed into a later solution.
  const CanDecoded late =
      dec.Decode(Encode("InsPosition", {{"Latitude", 49.0}, {"Longitude", 8.4}}, t + 500'000'000));
  ASSERT_TRUE(late.ins.has_value());
  EXPECT_TRUE(std::isnan(late.ins->altitude_m));
}

TEST_F(CanOdometryTest, UnknownIdsAndShortFramesCounted) {
  CanOdometryDecoder dec(db_, SpeedYaw());
  CanFrame unknown;
  unknown.id = 0x7FF;
  unknown.len = 8;
  for (int i = 0; i < 3; ++i) EXPECT_FALSE(dec.Decode(unknown).odometry);
  CanFrame rtr = Encode("VehicleDynamics", {}, 0);
  rtr.rtr = true;
  rtr.len = 0;
  EXPECT_FALSE(dec.Decode(rtr).odometry);
  CanFrame short_frame = Encode("VehicleDynamics", {{"VehicleSpeed", 10}}, 0);
  short_frame.len = 3;  // speed fits, yaw rate (bytes 2-3) does not
  const CanDecoded d = dec.Decode(short_frame);
  ASSERT_TRUE(d.odometry);
  EXPECT_TRUE(std::isnan(d.odometry->yaw_rate_radps));
  EXPECT_EQ(dec.Counters().unknown_ids, 3u);
  EXPECT_EQ(dec.Counters().short_frames, 2u);
  EXPECT_EQ(dec.Counters().frames, 5u);
  // Mapped-but-unrelated messages are neither unknown nor decoded.
  EXPECT_FALSE(dec.Decode(Encode("WheelSpeeds", {}, 0)).odometry);
  EXPECT_EQ(dec.Counters().unknown_ids, 3u);
}

TEST_F(CanOdometryTest, ConfigurationErrorsAreClear) {
  auto expect_error = [&](const CanOdometryOptions& o, const std::string& needle) {
    try {
      CanOdometryDecoder dec(db_, o);
      ADD_FAILURE() << "no error for " << needle;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  auto o = SpeedYaw();
  o.yaw_rate = {"VehicleDynamics", "NoSuchSignal"};
  expect_error(o, "odometry.dbc:22: message VehicleDynamics has no signal NoSuchSignal");
  o = SpeedYaw();
  o.vehicle_speed = {"DiagMux", "DiagB"};
  expect_error(o, "odometry.dbc:45: signal DiagB is multiplexed");
  o = SpeedYaw();
  o.yaw_rate = {"VehicleDynamics", "LatAccel"};  // m/s2 is no angular rate
  expect_error(o, "cannot convert unit 'm/s2'");
  o = SpeedYaw();
  o.vehicle_speed = {"Nope", "X"};
  expect_error(o, "no message named Nope");
  CanOdometryOptions empty;
  EXPECT_NE(CheckMessage(empty), "");
  empty.dbc_path = "x.dbc";
  EXPECT_NE(CheckMessage(empty), "");
  EXPECT_EQ(CheckMessage(SpeedYaw()), "");
}

TEST(UnitScaleTest, KnownUnits) {
  EXPECT_NEAR(*UnitScale("km/h", "speed"), 1 / 3.6, 1e-15);
  EXPECT_NEAR(*UnitScale("MPH", "speed"), 0.44704, 1e-15);
  EXPECT_NEAR(*UnitScale("deg/s", "rate"), kDeg, 1e-15);
  EXPECT_NEAR(*UnitScale("deg", "degrees"), 1.0, 1e-15);
  EXPECT_NEAR(*UnitScale("deg", "angle"), kDeg, 1e-15);
  EXPECT_FALSE(UnitScale("furlong/fortnight", "speed"));
}

}  // namespace
}  // namespace edgecarve
