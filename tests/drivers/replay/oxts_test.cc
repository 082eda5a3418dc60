#include "drivers/replay/oxts.h"

#include <gtest/gtest.h>

#include "core/common/error.h"

namespace edgecarve {
namespace {

constexpr const char* kGoodLine =
    "49.009347760599 8.4371344308375 114.45652008057 0.072242 0.001566 -0.2697266732051 "
    "-2.93 10.28 10.69 0.08 -0.07 0.005 0.84 9.91 0.04 0.13 9.95 0.016 -0.036 0.0033 0.016 "
    "-0.036 0.0006 0.428 0.058 4 7 4 4 0";

TEST(ParseOxtsLine, ReadsAllThirtyFields) {
  const OxtsRecord r = ParseOxtsLine(kGoodLine, "test:1");
  EXPECT_DOUBLE_EQ(r.lat_deg, 49.009347760599);
  EXPECT_DOUBLE_EQ(r.yaw, -0.2697266732051);
  EXPECT_DOUBLE_EQ(r.vf, 10.69);
  EXPECT_EQ(r.navstat, 4);
  EXPECT_EQ(r.numsats, 7);
  EXPECT_EQ(r.orimode, 0);
}

TEST(ParseOxtsLine, FormatRoundTripsExactly) {
  const OxtsRecord r = ParseOxtsLine(kGoodLine, "test:1");
  const OxtsRecord again = ParseOxtsLine(FormatOxtsLine(r), "test:2");
  EXPECT_EQ(r.AsFields(), again.AsFields());
}

TEST(ParseOxtsLine, TruncatedRecordNamesFileAndLine) {
  try {
    ParseOxtsLine("49.0 8.4 114.4 0.07", "oxts/data/0000000007.txt:1");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("oxts/data/0000000007.txt:1"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("4 fields"), std::string::npos);
  }
}

TEST(ParseOxtsLine, NonNumericFieldIsNamed) {
  std::string line = kGoodLine;
  line.replace(line.find("114.45652008057"), 15, "11x.45652008057");
  try {
    ParseOxtsLine(line, "f:3");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("field 3"), std::string::npos) << e.what();
  }
}

TEST(ParseOxtsLine, RejectsNonFinitePoseAndOutOfRangeLatitude) {
  std::string nan_line = kGoodLine;
  nan_line.replace(0, 15, "nan");
  EXPECT_THROW(ParseOxtsLine(nan_line, "f:1"), InputError);
  std::string far_line = kGoodLine;
  far_line.replace(0, 15, "95.0");
  EXPECT_THROW(ParseOxtsLine(far_line, "f:1"), InputError);
}

}  // namespace
}  // namespace edgecarve
