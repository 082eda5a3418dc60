#include "drivers/gnss/nmea.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/common/error.h"

namespace edgecarve {
namespace {

std::filesystem::path GnssData(const std::string& name) {
  return std::filesystem::path(EDGECARVE_SOURCE_DIR) / "tests/data/gnss" / name;
}

TEST(NmeaTest, ChecksumAndSplit) {
  // The classic NMEA reference sentence.
  const std::string gga = "$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47";
  const NmeaSentence s = SplitNmea(gga + "\r\n", "t");
  EXPECT_EQ(s.talker, "GP");
  EXPECT_EQ(s.type, "GGA");
  ASSERT_EQ(s.fields.size(), 14u);
  EXPECT_EQ(s.fields[8], "545.4");
  EXPECT_EQ(NmeaWithChecksum("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"),
            gga + "\r\n");
  try {
    SplitNmea("$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*48", "dev:3");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "dev:3: checksum mismatch: sentence says 48, computed 47");
  }
  EXPECT_THROW(SplitNmea("GPGGA,1*00", "t"), InputError);
  EXPECT_THROW(SplitNmea("$GPGGA,1", "t"), InputError);  // checksum required
  EXPECT_NO_THROW(SplitNmea("$GPGGA,1", "t", false));
  EXPECT_THROW(SplitNmea("$GPGGA,1*4", "t"), InputError);
  EXPECT_THROW(SplitNmea("$" + std::string(130, 'A'), "t"), InputError);
}

TEST(NmeaTest, ReferenceSentencesGiveAFix) {
  NmeaFixAssembler a;
  EXPECT_FALSE(
      a.AddLine("$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W*6A", "t"));
  const auto fix =
      a.AddLine("$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47", "t");
  ASSERT_TRUE(fix);
  EXPECT_NEAR(fix->latitude_deg, 48 + 7.038 / 60, 1e-12);
  EXPECT_NEAR(fix->longitude_deg, 11 + 31.0 / 60, 1e-12);
  EXPECT_EQ(fix->quality, FixQuality::kGps);
  EXPECT_EQ(fix->satellites, 8);
  EXPECT_DOUBLE_EQ(fix->altitude_msl_m, 545.4);
  EXPECT_DOUBLE_EQ(fix->EllipsoidalHeight(), 545.4 + 46.9);
  EXPECT_EQ(fix->time_ns, *ParseCalendarTimestamp("1994-03-23 12:35:19"));
  EXPECT_NEAR(fix->speed_mps, 22.4 * 1852 / 3600, 1e-12);
  EXPECT_DOUBLE_EQ(fix->course_deg, 84.4);
  EXPECT_DOUBLE_EQ(fix->horizontal_sigma_m, 2.5);  // quality 1, HDOP < 1
}

TEST(NmeaTest, NoDateUntilRmcUnlessFromClock) {
  const std::string gga =
      NmeaWithChecksum("GPGGA,101010.50,4807.038,S,01131.000,W,4,08,0.9,5,M,1,M,,");
  NmeaFixAssembler strict;
  EXPECT_FALSE(strict.AddLine(gga, "t"));
  EXPECT_EQ(strict.Counters().no_date, 1u);
  NmeaOptions o;
  o.date_from_clock = true;
  NmeaFixAssembler clock(o);
  const auto fix = clock.AddLine(gga, "t");
  ASSERT_TRUE(fix);
  EXPECT_LT(std::abs(fix->time_ns - RealtimeNowNs()), 13 * 3600 * kNanosPerSecond);
  EXPECT_EQ(fix->time_ns % (24 * 3600 * kNanosPerSecond), (36610 * kNanosPerSecond) + 500'000'000);
  EXPECT_LT(fix->latitude_deg, 0);
  EXPECT_LT(fix->longitude_deg, 0);
  EXPECT_DOUBLE_EQ(fix->horizontal_sigma_m, 0.02);  // RTK fixed
}

// Golden log: fixes, qualities, dates (with a midnight crossing), course and
// heading, and the corrupt sentences mixed in.
TEST(NmeaTest, GoldenDrive) {
  std::ifstream in(GnssData("drive.nmea"));
  ASSERT_TRUE(in);
  NmeaFixAssembler a;
  std::vector<GnssFix> fixes;
  std::string line;
  int no = 0;
  while (std::getline(in, line)) {
    if (auto f = a.AddLine(line, "drive.nmea:" + std::to_string(++no))) fixes.push_back(*f);
  }
  std::ifstream exp(GnssData("drive_expected.csv"));
  std::getline(exp, line);
  std::size_t i = 0;
  auto near_or_nan = [](double got, const std::string& want, double tol) {
    if (want == "nan") return std::isnan(got);
    return std::abs(got - std::stod(want)) <= tol;
  };
  while (std::getline(exp, line)) {
    ASSERT_LT(i, fixes.size());
    std::vector<std::string> c;
    std::stringstream ss(line);
    for (std::string f; std::getline(ss, f, ',');) c.push_back(f);
    ASSERT_EQ(c.size(), 9u);
    const GnssFix& f = fixes[i];
    EXPECT_EQ(f.time_ns, std::stoll(c[0])) << "fix " << i;
    EXPECT_NEAR(f.latitude_deg, std::stod(c[1]), 1e-12) << i;
    EXPECT_NEAR(f.longitude_deg, std::stod(c[2]), 1e-12) << i;
    EXPECT_NEAR(f.altitude_msl_m, std::stod(c[3]), 1e-9) << i;
    EXPECT_NEAR(f.geoid_separation_m, std::stod(c[4]), 1e-9) << i;
    EXPECT_EQ(static_cast<int>(f.quality), std::stoi(c[5])) << i;
    EXPECT_TRUE(near_or_nan(f.speed_mps, c[6], 1e-9)) << i << ": " << f.speed_mps << " vs " << c[6];
    EXPECT_TRUE(near_or_nan(f.course_deg, c[7], 1e-9)) << i;
    EXPECT_TRUE(near_or_nan(f.heading_deg, c[8], 1e-9)) << i;
    ++i;
  }
  EXPECT_EQ(i, fixes.size());
  EXPECT_EQ(i, 20u);
  // Bad checksum, no '$', truncated GGA, overlong TXT.
  EXPECT_EQ(a.Counters().bad_sentences, 4u);
  EXPECT_EQ(a.Counters().no_fix, 1u);
  EXPECT_EQ(a.Counters().ignored, 1u);  // GSV
}

TEST(NmeaTest, BadFieldsCountedNotFatal) {
  NmeaFixAssembler a;
  for (const char* body :
       {"GPGGA,2500,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,",
        "GPGGA,123519,4867.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,",
        "GPGGA,123519,4807.038,X,01131.000,E,1,08,0.9,545.4,M,46.9,M,,",
        "GPGGA,123519,4807.038,N,01131.000,E,9,08,0.9,545.4,M,46.9,M,,",
        "GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,abc,M,46.9,M,,",
        "GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,320394,003.1,W", "GPRMC,123519,A"}) {
    EXPECT_FALSE(a.AddLine(NmeaWithChecksum(body), "t")) << body;
  }
  EXPECT_EQ(a.Counters().bad_sentences, 7u);
  EXPECT_EQ(a.Counters().fixes, 0u);
}

}  // namespace
}  // namespace edgecarve
