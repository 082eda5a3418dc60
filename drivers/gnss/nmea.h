// NMEA 0183 sentences (GGA, RMC, VTG, HDT) and their assembly into fixes.
//
// A sentence is "$<talker><type>,f1,f2,...*HH" with HH the XOR of the bytes
// between '$' and '*'. Any talker (GP, GN, GL, GA, ...) is accepted.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/gnss/gnss_fix.h"

namespace edgecarve {

struct NmeaSentence {
  std::string talker;               // "GP", "GN", ...
  std::string type;                 // "GGA", "RMC", ...
  std::vector<std::string> fields;  // after the address field
};

// Splits and checks one sentence (trailing CR/LF allowed). Throws InputError
// naming `where` for a missing '$', a bad or missing checksum (when
// require_checksum) or a sentence longer than NMEA's 82 characters.
NmeaSentence SplitNmea(std::string_view line, const std::string& where,
                       bool require_checksum = true);

// XOR checksum of a sentence body (between '$' and '*').
std::uint8_t NmeaChecksum(std::string_view body);
// "$" + body + "*HH\r\n", for tests and simulators.
std::string NmeaWithChecksum(std::string_view body);

struct NmeaOptions {
  bool require_checksum = true;
  // NMEA times carry no date until the first RMC; when true, earlier fixes
  // take the date from the system clock (the day nearest to now), else they
  // are dropped (counted) until an RMC arrives.
  bool date_from_clock = false;
  // Course and speed from RMC/VTG older than this are not attached, ns.
  std::int64_t max_velocity_age_ns = 1'100'000'000;
  // Horizontal 1-sigma by fix quality when the receiver reports none, m
  // (index = quality 0..8), multiplied by max(1, HDOP) for quality 1 and 2.
  double sigma_by_quality_m[9] = {-1, 2.5, 0.8, 2.5, 0.02, 0.3, 5.0, -1, 0.02};

  void Check() const;  // throws OptionError
};

struct NmeaCounters {
  std::uint64_t sentences = 0;
  std::uint64_t bad_sentences = 0;  // framing, checksum or field errors
  std::uint64_t ignored = 0;        // well-formed sentences of other types
  std::uint64_t no_fix = 0;         // GGA with quality 0 or empty position
  std::uint64_t no_date = 0;        // fixes dropped before the first RMC
  std::uint64_t fixes = 0;
};

// Turns a sentence stream into fixes: GGA carries the epoch (position,
// quality, altitude); the date and course/speed come from the latest RMC
// (or VTG) and the heading from an HDT since the previous GGA.
class NmeaFixAssembler {
 public:
  explicit NmeaFixAssembler(const NmeaOptions& options = {}) : options_(options) {}

  // One line as received; returns a fix when the line completes one. Bad
  // lines are logged (rate-limited), counted and otherwise ignored.
  std::optional<GnssFix> AddLine(std::string_view line, const std::string& where);

  const NmeaCounters& Counters() const { return counters_; }

 private:
  std::optional<GnssFix> AddSentence(const NmeaSentence& s, const std::string& where);
  void LogBad(const std::string& message);

  NmeaOptions options_;
  NmeaCounters counters_;
  std::int64_t date_days_ = -1;  // days since 1970 of the latest RMC
  double date_tod_s_ = 0;        // its time of day
  TimestampNs velocity_time_ns_ = 0;
  double speed_mps_ = GnssFix::kNaN, course_deg_ = GnssFix::kNaN;
  double heading_deg_ = GnssFix::kNaN;
  std::uint64_t logged_bad_ = 0;
};

}  // namespace edgecarve
