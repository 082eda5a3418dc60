// Time: one type everywhere, signed 64-bit nanoseconds.
//
// Sensor timestamps are nanoseconds since the Unix epoch (UTC) on the common
// clock of the vehicle computer; durations are nanoseconds too. Nothing in
// edgecarve stores time as floating-point seconds.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace edgecarve {

using TimestampNs = std::int64_t;
using DurationNs = std::int64_t;

inline constexpr DurationNs kNanosPerMicro = 1'000;
inline constexpr DurationNs kNanosPerMilli = 1'000'000;
inline constexpr DurationNs kNanosPerSecond = 1'000'000'000;

constexpr double NanosToSeconds(DurationNs ns) { return static_cast<double>(ns) * 1e-9; }
constexpr double NanosToMillis(DurationNs ns) { return static_cast<double>(ns) * 1e-6; }
// Rounds to the nearest nanosecond.
DurationNs SecondsToNanos(double seconds);

// Parses "YYYY-MM-DD hh:mm:ss[.fraction]" (the KITTI timestamp format, read as
// UTC) into nanoseconds since the Unix epoch. Up to 9 fraction digits are
// exact; more are rejected. Returns nullopt on any malformed field.
std::optional<TimestampNs> ParseCalendarTimestamp(std::string_view text);

// Civil date to days since 1970-01-01 (proleptic Gregorian).
std::int64_t DaysFromCivil(int year, unsigned month, unsigned day);

// Formats a timestamp as "YYYY-MM-DD hh:mm:ss.nnnnnnnnn" (UTC), the inverse of
// ParseCalendarTimestamp.
std::string FormatCalendarTimestamp(TimestampNs t);

// Monotonic clock of this process, for measuring stage durations.
TimestampNs MonotonicNowNs();
// Wall clock (CLOCK_REALTIME), the common clock of sensor timestamps.
TimestampNs RealtimeNowNs();

}  // namespace edgecarve
