#include "core/common/time.h"

#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>

namespace edgecarve {
namespace {

// Reads exactly `digits` decimal digits at text[pos].
std::optional<int> ReadFixedDigits(std::string_view text, std::size_t pos, std::size_t digits) {
  if (pos + digits > text.size()) return std::nullopt;
  int value = 0;
  for (std::size_t i = 0; i < digits; ++i) {
    const char c = text[pos + i];
    if (c < '0' || c > '9') return std::nullopt;
    value = value * 10 + (c - '0');
  }
  return value;
}

constexpr bool IsLeapYear(int year) {
  return (year % 4 == 0 && year % 100 != 0) || year % 400 == 0;
}

constexpr unsigned DaysInMonth(int year, unsigned month) {
  constexpr unsigned kDays[] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  return month == 2 && IsLeapYear(year) ? 29 : kDays[month - 1];
}

}  // namespace

DurationNs SecondsToNanos(double seconds) {
  return static_cast<DurationNs>(std::llround(seconds * 1e9));
}

std::int64_t DaysFromCivil(int year, unsigned month, unsigned day) {
  // Era-based conversion: 400-year eras of 146097 days, years starting in March.
  year -= month <= 2 ? 1 : 0;
  const std::int64_t era = (year >= 0 ? year : year - 399) / 400;
  const auto year_of_era = static_cast<unsigned>(year - era * 400);
  const unsigned day_of_year = (153 * (month + (month > 2 ? -3 : 9)) + 2) / 5 + day - 1;
  const unsigned day_of_era = year_of_era * 365 + year_of_era / 4 - year_of_era / 100 + day_of_year;
  return era * 146097 + static_cast<std::int64_t>(day_of_era) - 719468;
}

std::optional<TimestampNs> ParseCalendarTimestamp(std::string_view text) {
  // Layout: YYYY-MM-DD hh:mm:ss[.f{1,9}]
  while (!text.empty() && (text.back() == '\r' || text.back() == ' ')) text.remove_suffix(1);
  if (text.size() < 19 || text[4] != '-' || text[7] != '-' || text[10] != ' ' || text[13] != ':' ||
      text[16] != ':') {
    return std::nullopt;
  }
  const auto year = ReadFixedDigits(text, 0, 4);
  const auto month = ReadFixedDigits(text, 5, 2);
  const auto day = ReadFixedDigits(text, 8, 2);
  const auto hour = ReadFixedDigits(text, 11, 2);
  const auto minute = ReadFixedDigits(text, 14, 2);
  const auto second = ReadFixedDigits(text, 17, 2);
  if (!year || !month || !day || !hour || !minute || !second) return std::nullopt;
  if (*month < 1 || *month > 12 || *day < 1 ||
      static_cast<unsigned>(*day) > DaysInMonth(*year, static_cast<unsigned>(*month)) ||
      *hour > 23 || *minute > 59 || *second > 60) {
    return std::nullopt;
  }
  std::int64_t fraction_ns = 0;
  if (text.size() > 19) {
    if (text[19] != '.' || text.size() == 20 || text.size() > 29) return std::nullopt;
    const std::size_t digits = text.size() - 20;
    const auto fraction = ReadFixedDigits(text, 20, digits);
    if (!fraction) return std::nullopt;
    fraction_ns = *fraction;
    for (std::size_t i = digits; i < 9; ++i) fraction_ns *= 10;
  }
  const std::int64_t days =
      DaysFromCivil(*year, static_cast<unsigned>(*month), static_cast<unsigned>(*day));
  const std::int64_t seconds = days * 86400 + *hour * 3600 + *minute * 60 + *second;
  // int64 ns spans 1677..2262; years beyond would overflow.
  if (seconds >= std::numeric_limits<TimestampNs>::max() / kNanosPerSecond ||
      seconds <= std::numeric_limits<TimestampNs>::min() / kNanosPerSecond) {
    return std::nullopt;
  }
  return seconds * kNanosPerSecond + fraction_ns;
}

std::string FormatCalendarTimestamp(TimestampNs t) {
  std::int64_t seconds = t / kNanosPerSecond;
  std::int64_t fraction = t % kNanosPerSecond;
  if (fraction < 0) {
    fraction += kNanosPerSecond;
    seconds -= 1;
  }
  const std::time_t as_time_t = static_cast<std::time_t>(seconds);
  std::tm utc{};
  gmtime_r(&as_time_t, &utc);
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%04d-%02d-%02d %02d:%02d:%02d.%09lld", utc.tm_year + 1900,
                utc.tm_mon + 1, utc.tm_mday, utc.tm_hour, utc.tm_min, utc.tm_sec,
                static_cast<long long>(fraction));
  return buffer;
}

TimestampNs MonotonicNowNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<TimestampNs>(ts.tv_sec) * kNanosPerSecond + ts.tv_nsec;
}

TimestampNs RealtimeNowNs() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<TimestampNs>(ts.tv_sec) * kNanosPerSecond + ts.tv_nsec;
}

}  // namespace edgecarve
