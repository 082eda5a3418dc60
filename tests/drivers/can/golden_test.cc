// Golden test: the committed candump log decoded by our DBC decoder must
// match canmatrix's values (tests/data/can/make_golden.py).
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <sstream>

#include "core/common/error.h"
#include "drivers/can/candump_log.h"
#include "drivers/can/dbc.h"
#include "tests/drivers/can/can_test_data.h"

namespace edgecarve {
namespace {

TEST(CanGoldenTest, DecodesLikeCanmatrix) {
  const DbcDatabase db = DbcDatabase::Load(CanTestData("odometry.dbc"));
  std::map<int, CandumpLine> frames;  // by log line
  CandumpLogReader reader(CanTestData("odometry.log"));
  CandumpLine line;
  while (reader.Next(&line)) frames[reader.LineNumber()] = line;
  // Corrupt hex, truncated, bad timestamp and 10 bytes on classic CAN.
  EXPECT_EQ(reader.BadLines(), 4u);
  EXPECT_EQ(frames.size(), 86u);

  std::ifstream expected(CanTestData("odometry_expected.csv"));
  std::string row;
  std::getline(expected, row);  // header
  int checked = 0;
  while (std::getline(expected, row)) {
    std::istringstream in(row);
    std::string no, id, signal, value;
    std::getline(in, no, ',');
    std::getline(in, id, ',');
    std::getline(in, signal, ',');
    std::getline(in, value, ',');
    const auto it = frames.find(std::stoi(no));
    ASSERT_NE(it, frames.end()) << row;
    const CanFrame& f = it->second.frame;
    const DbcMessage* msg = db.Find(f.id, f.extended);
    ASSERT_NE(msg, nullptr) << row;
    const DbcSignal* sig = msg->FindSignal(signal);
    ASSERT_NE(sig, nullptr) << row;
    ASSERT_TRUE(SignalFits(*sig, f.len)) << row;
    const double want = std::stod(value);
    EXPECT_NEAR(DecodeSignal(*sig, f.data.data()), want, 1e-9 * std::max(1.0, std::abs(want)))
        << row;
    ++checked;
  }
  EXPECT_EQ(checked, 228);
}

TEST(CandumpLogTest, ParsesVariants) {
  CandumpLine l = ParseCandumpLine("(1700000000.000001) can0 1A0#0E100E10", "t");
  EXPECT_EQ(l.frame.time_ns, 1700000000'000001000);
  EXPECT_EQ(l.interface, "can0");
  EXPECT_EQ(l.frame.id, 0x1A0u);
  EXPECT_FALSE(l.frame.extended);
  ASSERT_EQ(l.frame.len, 4);
  EXPECT_EQ(l.frame.data[1], 0x10);

  l = ParseCandumpLine("(1.5) vcan1 18FEF100#0102 T extra", "t");
  EXPECT_EQ(l.frame.time_ns, 1'500'000'000);
  EXPECT_TRUE(l.frame.extended);
  EXPECT_EQ(l.frame.id, 0x18FEF100u);
  EXPECT_EQ(l.frame.len, 2);

  l = ParseCandumpLine("(2.0) can0 123##3DEADBEEF00112233445566778899AABBCCDDEEFF", "t");
  EXPECT_TRUE(l.frame.fd);
  EXPECT_EQ(l.frame.fd_flags, 3);
  EXPECT_EQ(l.frame.len, 20);
  EXPECT_EQ(l.frame.data[19], 0xFF);

  l = ParseCandumpLine("(2.0) can0 321#R", "t");
  EXPECT_TRUE(l.frame.rtr);
  EXPECT_EQ(l.frame.len, 0);
  l = ParseCandumpLine("(2.0) can0 321#R5", "t");
  EXPECT_EQ(l.frame.len, 5);
  l = ParseCandumpLine("(2.0) can0 321#", "t");
  EXPECT_EQ(l.frame.len, 0);
  EXPECT_FALSE(l.frame.rtr);
  EXPECT_EQ(FormatCanFrame(ParseCandumpLine("(2) c 18FEF100#0A0B", "t").frame), "18FEF100#0A0B");

  for (const char* bad :
       {"", "(1) can0", "(x) can0 1A0#00", "(1) can0 1A#00", "(1) can0 800#00", "(1) can0 1A0#0",
        "(1) can0 1A0#GG", "(1) can0 1A0#R9", "(1) can0 123##0012", "(1) can0 123##",
        "(1) can0 1A0#000102030405060708"}) {
    EXPECT_THROW(ParseCandumpLine(bad, "log:1"), InputError) << bad;
  }
}

}  // namespace
}  // namespace edgecarve
