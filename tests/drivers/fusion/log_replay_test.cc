// Logs replayed on the daemon clock (drivers/fusion/log_replay.h): record
// times shifted by one constant, released when CLOCK_REALTIME reaches them,
// the pacing timerfd as the poll descriptor, and the first-record anchors.
#include "drivers/fusion/log_replay.h"

#include <gtest/gtest.h>
#include <poll.h>

#include <fstream>

#include "core/common/error.h"
#include "drivers/gnss/nmea.h"
#include "tests/common/test_support.h"

namespace edgecarve {
namespace {

TEST(LogReplayTest, CandumpRecordsAreShiftedAndPaced) {
  testing::TempDir dir;
  const auto path = dir / "x.log";
  std::ofstream(path) << "(100.000000) can0 1A0#01\n"
                         "(100.300000) can1 1A0#02\n"  // filtered out
                         "(100.400000) can0 1A0#03\n";
  ASSERT_EQ(FirstCandumpTime(path.string(), "can0"), 100 * kNanosPerSecond);
  // Record 100.0 s is due 0.2 s from now, 100.4 s 0.6 s from now.
  const TimestampNs anchor = RealtimeNowNs() + 200 * kNanosPerMilli;
  ReplayedCandumpInput in(path.string(), "can0", {anchor - 100 * kNanosPerSecond, true});
  ASSERT_EQ(in.Open(), "");
  CanFrame f;
  EXPECT_EQ(in.Next(&f, 0), ReadStatus::kTimeout);  // not due yet
  ASSERT_GE(in.PollFd(), 0);
  pollfd p{in.PollFd(), POLLIN, 0};
  EXPECT_EQ(poll(&p, 1, 5000), 1);  // the timer fires when the record is due
  ASSERT_EQ(in.Next(&f, 0), ReadStatus::kOk);
  EXPECT_EQ(f.time_ns, anchor);
  EXPECT_GE(RealtimeNowNs(), anchor);
  EXPECT_EQ(f.data[0], 1);
  // A blocking wait inside Next() works too.
  ASSERT_EQ(in.Next(&f, 3 * kNanosPerSecond), ReadStatus::kOk);
  EXPECT_EQ(f.time_ns, anchor + 400 * kNanosPerMilli);
  EXPECT_GE(RealtimeNowNs(), f.time_ns);
  EXPECT_EQ(f.data[0], 3);
  EXPECT_EQ(in.Next(&f, 0), ReadStatus::kEndOfStream);
}

TEST(LogReplayTest, UnpacedNmeaLogIsShiftedOnly) {
  testing::TempDir dir;
  const auto path = dir / "x.nmea";
  std::ofstream(path)
      << NmeaWithChecksum("GPRMC,100000.00,A,4807.0000,N,01134.0000,E,0.0,0.0,140326,,,A")
      << NmeaWithChecksum("GPGGA,100000.00,4807.0000,N,01134.0000,E,4,12,0.7,500.0,M,47.0,M,,")
      << NmeaWithChecksum("GPGGA,100001.00,4807.0000,N,01134.0000,E,4,12,0.7,500.0,M,47.0,M,,");
  NmeaSerialOptions o;
  o.device = path.string();
  const std::optional<TimestampNs> first = FirstNmeaFixTime(o);
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(FormatCalendarTimestamp(*first).substr(0, 19), "2026-03-14 10:00:00");
  const DurationNs shift = 1000 * kNanosPerSecond;  // any shift; unpaced means at once
  ReplayedNmeaLogStream in(o, {shift, false});
  ASSERT_EQ(in.Open(), "");
  EXPECT_EQ(in.PollFd(), -1);
  GnssFix fix;
  ASSERT_EQ(in.Next(&fix, 0), ReadStatus::kOk);
  EXPECT_EQ(fix.time_ns, *first + shift);
  ASSERT_EQ(in.Next(&fix, 0), ReadStatus::kOk);
  EXPECT_EQ(fix.time_ns, *first + shift + kNanosPerSecond);
  EXPECT_EQ(in.Next(&fix, 0), ReadStatus::kEndOfStream);
}

TEST(LogReplayTest, MissingLogsAreErrorsNamingTheFile) {
  try {
    FirstCandumpTime("/nonexistent/x.log", "");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/x.log"), std::string::npos);
  }
  ReplayedCandumpInput in("/nonexistent/x.log", "", {});
  EXPECT_NE(in.Open().find("/nonexistent/x.log"), std::string::npos);
}

}  // namespace
}  // namespace edgecarve
