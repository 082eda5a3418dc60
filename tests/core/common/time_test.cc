#include "core/common/time.h"

#include <gtest/gtest.h>

namespace edgecarve {
namespace {

TEST(CalendarTimestamp, ParsesKittiFormatExactly) {
  const auto t = ParseCalendarTimestamp("2011-09-26 13:08:24.973999360");
  ASSERT_TRUE(t.has_value());
  // 2011-09-26 is day 15243 since the epoch.
  EXPECT_EQ(*t, (15243LL * 86400 + 13 * 3600 + 8 * 60 + 24) * kNanosPerSecond + 973999360);
}

TEST(CalendarTimestamp, ShortFractionsScale) {
  EXPECT_EQ(*ParseCalendarTimestamp("1970-01-01 00:00:01.5"), 1'500'000'000);
  EXPECT_EQ(*ParseCalendarTimestamp("1970-01-01 00:00:00"), 0);
}

TEST(CalendarTimestamp, RejectsMalformed) {
  for (const char* bad :
       {"", "2011-09-26", "2011-13-01 00:00:00", "2011-02-30 00:00:00", "2011-09-26 25:00:00",
        "2011-09-26 13:08:24.", "2011-09-26 13:08:24.1234567890", "2011-09-26T13:08:24",
        "2011-09-26 13:08:2x.1", "abcd-09-26 13:08:24"}) {
    EXPECT_FALSE(ParseCalendarTimestamp(bad).has_value()) << bad;
  }
}

TEST(CalendarTimestamp, FormatRoundTrips) {
  for (const TimestampNs t : {0LL, 1317042504973999360LL, 1893456000123456789LL}) {
    EXPECT_EQ(*ParseCalendarTimestamp(FormatCalendarTimestamp(t)), t);
  }
}

TEST(Durations, Conversions) {
  EXPECT_EQ(SecondsToNanos(0.1), 100'000'000);
  EXPECT_EQ(SecondsToNanos(-2.5), -2'500'000'000);
  EXPECT_DOUBLE_EQ(NanosToSeconds(1'500'000'000), 1.5);
  EXPECT_DOUBLE_EQ(NanosToMillis(2'500'000), 2.5);
}

TEST(Clocks, MonotonicNeverGoesBack) {
  const TimestampNs a = MonotonicNowNs();
  const TimestampNs b = MonotonicNowNs();
  EXPECT_LE(a, b);
  EXPECT_GT(RealtimeNowNs(), *ParseCalendarTimestamp("2020-01-01 00:00:00"));
}

}  // namespace
}  // namespace edgecarve
