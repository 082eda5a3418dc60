#include "drivers/can/dbc.h"

#include <gtest/gtest.h>

#include <random>

#include "core/common/error.h"
#include "tests/drivers/can/can_test_data.h"

namespace edgecarve {
namespace {

std::string ParseError(const std::string& text) {
  try {
    DbcDatabase::Parse(text, "bad.dbc");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(DbcTest, ParsesTheOdometryDatabase) {
  const DbcDatabase db = DbcDatabase::Load(CanTestData("odometry.dbc"));
  ASSERT_EQ(db.Messages().size(), 7u);
  const DbcMessage* wheels = db.Find(0x1A0, false);
  ASSERT_NE(wheels, nullptr);
  EXPECT_EQ(wheels->name, "WheelSpeeds");
  EXPECT_EQ(wheels->dlc, 8);
  ASSERT_EQ(wheels->signals.size(), 4u);
  const DbcSignal& fl = wheels->signals[0];
  EXPECT_EQ(fl.name, "WheelSpeedFL");
  EXPECT_EQ(fl.start_bit, 7);
  EXPECT_EQ(fl.length, 16);
  EXPECT_FALSE(fl.little_endian);
  EXPECT_FALSE(fl.is_signed);
  EXPECT_DOUBLE_EQ(fl.factor, 0.01);
  EXPECT_DOUBLE_EQ(fl.maximum, 655.35);
  EXPECT_EQ(fl.unit, "km/h");
  const DbcMessage* pos = db.Find(0x18FF0101, true);
  ASSERT_NE(pos, nullptr);
  EXPECT_EQ(pos->name, "InsPosition");
  EXPECT_EQ(db.Find(0x18FF0101, false), nullptr);
  const DbcSignal* steer = db.FindByName("VehicleDynamics")->FindSignal("SteeringAngle");
  ASSERT_NE(steer, nullptr);
  EXPECT_DOUBLE_EQ(steer->offset, -5.0);
  const DbcMessage* mux = db.FindByName("DiagMux");
  EXPECT_TRUE(mux->signals[0].multiplexor);
  EXPECT_EQ(mux->signals[2].multiplex_value, 1);
  EXPECT_NE(db.CheckSignalUsable(mux->signals[1]).find("odometry.dbc:44"), std::string::npos)
      << db.CheckSignalUsable(mux->signals[1]);
  EXPECT_EQ(db.CheckSignalUsable(*steer), "");
}

TEST(DbcTest, PlatformNotesExamples) {
  // 7|16@0+ (0.01,0) on 1A0#0E10... is 36.0 km/h; 7|16@0- on 00FA is 2.5 deg/s.
  DbcSignal s;
  s.start_bit = 7;
  s.length = 16;
  s.little_endian = false;
  s.factor = 0.01;
  const std::uint8_t a[8] = {0x0E, 0x10, 0x0E, 0x10};
  EXPECT_NEAR(DecodeSignal(s, a), 36.0, 1e-12);
  s.is_signed = true;
  const std::uint8_t b[8] = {0x00, 0xFA};
  EXPECT_NEAR(DecodeSignal(s, b), 2.5, 1e-12);
  const std::uint8_t c[8] = {0xFF, 0x06};  // -250
  EXPECT_NEAR(DecodeSignal(s, c), -2.5, 1e-12);
}

TEST(DbcTest, ErrorsNameFileAndLine) {
  EXPECT_NE(ParseError("VERSION \"\"\n\nBO_ 12 Foo 8 X\n").find("bad.dbc:3"), std::string::npos);
  EXPECT_NE(ParseError(" SG_ A : 0|8@1+ (1,0) [0|1] \"\" X\n").find("SG_ before any BO_"),
            std::string::npos);
  const std::string bad_order = ParseError("BO_ 1 M: 8 X\n SG_ A : 0|8@2+ (1,0) [0|1] \"\" X\n");
  EXPECT_NE(bad_order.find("bad.dbc:2"), std::string::npos) << bad_order;
  EXPECT_NE(bad_order.find("byte order"), std::string::npos) << bad_order;
  const std::string overflow = ParseError("BO_ 1 M: 2 X\n\n SG_ A : 8|16@1+ (1,0) [0|1] \"\" X\n");
  EXPECT_NE(overflow.find("bad.dbc:3"), std::string::npos) << overflow;
  EXPECT_NE(overflow.find("does not fit"), std::string::npos) << overflow;
  EXPECT_NE(ParseError("BO_ 1 M: 8 X\n SG_ A : 0|8@1+ (1,0) [0|1] km/h X\n").find("unit"),
            std::string::npos);
  EXPECT_NE(ParseError("BO_ 1 M: 8 X\nBO_ 1 N: 8 X\n").find("duplicate"), std::string::npos);
  EXPECT_NE(ParseError("BO_ 2048 M: 8 X\n").find("0x7FF"), std::string::npos);
  EXPECT_NE(ParseError("BO_ 1 M: 8 X\n SG_ A : 0|0@1+ (1,0) [0|1] \"\" X\n").find("length"),
            std::string::npos);
  EXPECT_NE(ParseError("BO_ 1 M: 8 X\n SG_ A : 0|8@1+ (0,0) [0|1] \"\" X\n").find("factor"),
            std::string::npos);
  EXPECT_NE(ParseError("BO_ 1 M: 8 X\n SG_ A x3 : 0|8@1+ (1,0) [0|1] \"\" X\n").find("multiplexer"),
            std::string::npos);
  try {
    DbcDatabase::Load("/nonexistent/x.dbc");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/x.dbc"), std::string::npos);
  }
}

TEST(DbcTest, EncodeDecodeRoundTrip) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> start(0, 63), len(1, 32), coin(0, 1);
  int tested = 0;
  while (tested < 2000) {
    DbcSignal s;
    s.start_bit = start(rng);
    s.length = len(rng);
    s.little_endian = coin(rng);
    s.is_signed = coin(rng);
    s.factor = 0.5;
    s.offset = -3;
    if (!SignalFits(s, 8)) continue;
    // Motorola walks can also run off the front of the frame.
    std::uint8_t data[8];
    for (auto& d : data) d = static_cast<std::uint8_t>(rng());
    std::uint8_t before[8];
    std::copy(data, data + 8, before);
    const std::int64_t max_raw =
        s.is_signed ? (std::int64_t{1} << (s.length - 1)) - 1 : (std::int64_t{1} << s.length) - 1;
    const std::int64_t min_raw = s.is_signed ? -(std::int64_t{1} << (s.length - 1)) : 0;
    std::uniform_int_distribution<std::int64_t> raw_dist(min_raw, max_raw);
    const std::int64_t raw = raw_dist(rng);
    EncodeSignal(s, raw * s.factor + s.offset, data);
    ASSERT_EQ(ExtractRaw(s, data), raw) << s.start_bit << "|" << s.length << "@" << s.little_endian;
    // Bits outside the signal are untouched.
    EncodeSignal(s, ExtractRaw(s, before) * s.factor + s.offset, data);
    ASSERT_TRUE(std::equal(data, data + 8, before));
    ++tested;
  }
  DbcSignal s;
  s.length = 8;
  std::uint8_t d[8] = {};
  EncodeSignal(s, 1000, d);  // saturates
  EXPECT_EQ(d[0], 255);
  EncodeSignal(s, -5, d);
  EXPECT_EQ(d[0], 0);
}

}  // namespace
}  // namespace edgecarve

namespace edgecarve {
namespace {

// Lenient mode (the daemon's default): malformed lines are skipped with
// their file:line, the rest of the database stays usable.
TEST(DbcTest, LenientModeSkipsMalformedLinesAndNamesThem) {
  const std::string text =
      "BO_ 100 Good: 8 X\n"
      " SG_ Speed : 0|16@1+ (0.01,0) [0|655] \"km/h\" X\n"
      " SG_ TooFar : 99|16@1+ (1,0) [0|1] \"\" X\n"
      "BO_ notanumber Junk: 8 X\n"
      " SG_ Orphan : 0|8@1+ (1,0) [0|1] \"\" X\n"
      "BO_ 101 Other: 2 X\n"
      " SG_ Yaw : 0|16@1- (0.01,0) [-327|327] \"deg/s\" X\n";
  EXPECT_NE(ParseError(text).find("bad.dbc:3:"), std::string::npos);  // strict: the first error
  std::vector<std::string> errors;
  const DbcDatabase db = DbcDatabase::Parse(text, "bad.dbc", &errors);
  ASSERT_EQ(errors.size(), 2u);
  EXPECT_NE(errors[0].find("bad.dbc:3:"), std::string::npos) << errors[0];
  EXPECT_NE(errors[0].find("does not fit"), std::string::npos) << errors[0];
  EXPECT_NE(errors[1].find("bad.dbc:4:"), std::string::npos) << errors[1];
  ASSERT_EQ(db.Messages().size(), 2u);  // Junk and its signal are gone
  EXPECT_NE(db.FindByName("Good")->FindSignal("Speed"), nullptr);
  EXPECT_EQ(db.FindByName("Good")->FindSignal("TooFar"), nullptr);
  EXPECT_NE(db.FindByName("Other")->FindSignal("Yaw"), nullptr);
  EXPECT_EQ(db.FindByName("Other")->signals.size(), 1u);
}

}  // namespace
}  // namespace edgecarve
