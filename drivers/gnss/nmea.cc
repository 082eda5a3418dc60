#include "drivers/gnss/nmea.h"

#include <charconv>
#include <cmath>
#include <cstdio>

#include "core/common/error.h"
#include "core/common/log.h"
#include "core/common/options.h"

namespace edgecarve {
namespace {

// NMEA 0183 allows 82 characters, but high-precision receivers send longer
// GGA/RMC; anything past this is noise.
constexpr std::size_t kMaxSentenceChars = 120;
constexpr double kKnotsToMps = 1852.0 / 3600.0;
constexpr std::uint64_t kMaxLoggedBadLines = 20;
constexpr std::int64_t kSecondsPerDay = 86400;

int Hex(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

double Number(const std::string& s, const char* what, const std::string& where) {
  double v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || p != s.data() + s.size() || !std::isfinite(v)) {
    throw InputError(where, std::string("bad ") + what + " '" + s + "'");
  }
  return v;
}

// Number() for counts and codes: casting a value beyond int's range to int
// would be undefined.
int SmallInt(const std::string& s, const char* what, const std::string& where) {
  const double v = Number(s, what, where);
  if (std::abs(v) > 1e6) throw InputError(where, std::string("bad ") + what + " '" + s + "'");
  return static_cast<int>(v);
}

double OptionalNumber(const std::string& s, const char* what, const std::string& where) {
  return s.empty() ? GnssFix::kNaN : Number(s, what, where);
}

// "hhmmss[.fff]" to ns since midnight, exactly.
std::int64_t TimeOfDayNs(const std::string& s, const std::string& where) {
  auto digit = [&](std::size_t i) {
    if (i >= s.size() || s[i] < '0' || s[i] > '9')
      throw InputError(where, "bad UTC time '" + s + "'");
    return s[i] - '0';
  };
  const int hh = digit(0) * 10 + digit(1), mm = digit(2) * 10 + digit(3);
  const int ss = digit(4) * 10 + digit(5);
  if (hh > 23 || mm > 59 || ss > 60) throw InputError(where, "bad UTC time '" + s + "'");
  std::int64_t frac_ns = 0;
  if (s.size() > 6) {
    if (s[6] != '.' || s.size() > 16) throw InputError(where, "bad UTC time '" + s + "'");
    std::int64_t scale = kNanosPerSecond / 10;
    for (std::size_t i = 7; i < s.size(); ++i, scale /= 10) frac_ns += digit(i) * scale;
  }
  return ((hh * 60 + mm) * 60 + ss) * kNanosPerSecond + frac_ns;
}

// ddmm.mmmm / dddmm.mmmm with hemisphere to signed degrees.
double Angle(const std::string& value, const std::string& hemi, int max_deg,
             const std::string& where) {
  const double v = Number(value, "coordinate", where);
  const double deg = std::floor(v / 100.0);
  const double minutes = v - deg * 100.0;
  if (v < 0 || minutes >= 60.0 || deg > max_deg) {
    throw InputError(where, "bad coordinate '" + value + "'");
  }
  double out = deg + minutes / 60.0;
  if (out > max_deg) throw InputError(where, "coordinate '" + value + "' out of range");
  const char pos = max_deg == 90 ? 'N' : 'E', neg = max_deg == 90 ? 'S' : 'W';
  if (hemi.size() != 1 || (hemi[0] != pos && hemi[0] != neg)) {
    throw InputError(where, "bad hemisphere '" + hemi + "'");
  }
  return hemi[0] == neg ? -out : out;
}

void RequireFields(const NmeaSentence& s, std::size_t n, const std::string& where) {
  if (s.fields.size() < n) {
    throw InputError(where, s.type + " with " + std::to_string(s.fields.size()) +
                                " fields, expected at least " + std::to_string(n));
  }
}

}  // namespace

const char* ToString(FixQuality q) {
  switch (q) {
    case FixQuality::kNone:
      return "none";
    case FixQuality::kGps:
      return "gps";
    case FixQuality::kDgps:
      return "dgps";
    case FixQuality::kPps:
      return "pps";
    case FixQuality::kRtkFixed:
      return "rtk-fixed";
    case FixQuality::kRtkFloat:
      return "rtk-float";
    case FixQuality::kDeadReckoning:
      return "dead-reckoning";
    case FixQuality::kManual:
      return "manual";
    case FixQuality::kSimulated:
      return "simulated";
  }
  return "unknown";
}

std::uint8_t NmeaChecksum(std::string_view body) {
  std::uint8_t x = 0;
  for (char c : body) x ^= static_cast<std::uint8_t>(c);
  return x;
}

std::string NmeaWithChecksum(std::string_view body) {
  char tail[8];
  std::snprintf(tail, sizeof tail, "*%02X\r\n", NmeaChecksum(body));
  return "$" + std::string(body) + tail;
}

NmeaSentence SplitNmea(std::string_view line, const std::string& where, bool require_checksum) {
  while (!line.empty() && (line.back() == '\r' || line.back() == '\n')) line.remove_suffix(1);
  if (line.size() + 2 > kMaxSentenceChars) {
    throw InputError(where, "sentence of " + std::to_string(line.size()) +
                                " characters, longer than " + std::to_string(kMaxSentenceChars));
  }
  if (line.empty() || line[0] != '$') throw InputError(where, "sentence does not start with '$'");
  std::string_view body = line.substr(1);
  const std::size_t star = body.find('*');
  if (star != std::string_view::npos) {
    const std::string_view hex = body.substr(star + 1);
    if (hex.size() != 2 || Hex(hex[0]) < 0 || Hex(hex[1]) < 0) {
      throw InputError(where, "malformed checksum '" + std::string(hex) + "'");
    }
    body = body.substr(0, star);
    const int want = Hex(hex[0]) * 16 + Hex(hex[1]);
    const int got = NmeaChecksum(body);
    if (want != got) {
      char msg[64];
      std::snprintf(msg, sizeof msg, "checksum mismatch: sentence says %02X, computed %02X", want,
                    got);
      throw InputError(where, msg);
    }
  } else if (require_checksum) {
    throw InputError(where, "sentence without checksum");
  }
  NmeaSentence s;
  std::size_t b = 0;
  bool first = true;
  for (;;) {
    const std::size_t comma = body.find(',', b);
    const std::string_view f =
        body.substr(b, comma == std::string_view::npos ? body.npos : comma - b);
    if (first) {
      if (f.size() < 4 || f.size() > 6)
        throw InputError(where, "bad address field '" + std::string(f) + "'");
      // Proprietary sentences ("$PUBX") have a one-letter talker.
      const std::size_t talker_len = f[0] == 'P' ? 1 : 2;
      s.talker = std::string(f.substr(0, talker_len));
      s.type = std::string(f.substr(talker_len));
      first = false;
    } else {
      s.fields.emplace_back(f);
    }
    if (comma == std::string_view::npos) break;
    b = comma + 1;
  }
  return s;
}

void NmeaOptions::Check() const {
  if (max_velocity_age_ns <= 0)
    throw BadOption("max_velocity_age_ns", max_velocity_age_ns, "must be > 0");
  for (int q = 1; q <= 6; ++q) {
    if (q != 3 && !(sigma_by_quality_m[q] > 0)) {
      throw BadOption("sigma_by_quality_m[" + std::to_string(q) + "]", sigma_by_quality_m[q],
                      "must be > 0");
    }
  }
}

void NmeaFixAssembler::LogBad(const std::string& message) {
  ++counters_.bad_sentences;
  if (logged_bad_ < kMaxLoggedBadLines) {
    ++logged_bad_;
    EC_LOG(kWarning, "gnss") << "skipping NMEA: " << message
                             << (logged_bad_ == kMaxLoggedBadLines ? " (further ones not logged)"
                                                                   : "");
  }
}

std::optional<GnssFix> NmeaFixAssembler::AddLine(std::string_view line, const std::string& where) {
  if (line.find_first_not_of(" \t\r\n") == std::string_view::npos) return std::nullopt;
  ++counters_.sentences;
  try {
    return AddSentence(SplitNmea(line, where, options_.require_checksum), where);
  } catch (const InputError& e) {
    LogBad(e.what());
    return std::nullopt;
  }
}

std::optional<GnssFix> NmeaFixAssembler::AddSentence(const NmeaSentence& s,
                                                     const std::string& where) {
  if (s.type == "RMC") {
    RequireFields(s, 9, where);
    const std::int64_t tod = TimeOfDayNs(s.fields[0], where);
    const std::string& d = s.fields[8];
    if (d.size() != 6) throw InputError(where, "bad RMC date '" + d + "'");
    const int day = static_cast<int>(Number(d.substr(0, 2), "day", where));
    const int month = static_cast<int>(Number(d.substr(2, 2), "month", where));
    const int yy = static_cast<int>(Number(d.substr(4, 2), "year", where));
    if (day < 1 || day > 31 || month < 1 || month > 12)
      throw InputError(where, "bad RMC date '" + d + "'");
    // Two-digit years: 1980..2079 (GPS epoch onwards).
    date_days_ = DaysFromCivil(yy < 80 ? 2000 + yy : 1900 + yy, static_cast<unsigned>(month),
                               static_cast<unsigned>(day));
    date_tod_s_ = static_cast<double>(tod) * 1e-9;
    if (s.fields[1] == "A") {
      const double knots = OptionalNumber(s.fields[6], "speed", where);
      speed_mps_ = knots * kKnotsToMps;
      course_deg_ = OptionalNumber(s.fields[7], "course", where);
      velocity_time_ns_ = date_days_ * kSecondsPerDay * kNanosPerSecond + tod;
    }
    return std::nullopt;
  }
  if (s.type == "VTG") {
    RequireFields(s, 7, where);
    course_deg_ = OptionalNumber(s.fields[0], "course", where);
    // Prefer km/h (exact) over knots.
    const double kmh = OptionalNumber(s.fields[6], "speed", where);
    speed_mps_ =
        std::isnan(kmh) ? OptionalNumber(s.fields[4], "speed", where) * kKnotsToMps : kmh / 3.6;
    velocity_time_ns_ = -1;  // VTG has no time: valid for the next GGA only
    return std::nullopt;
  }
  if (s.type == "HDT") {
    RequireFields(s, 1, where);
    heading_deg_ = OptionalNumber(s.fields[0], "heading", where);
    return std::nullopt;
  }
  if (s.type != "GGA") {
    ++counters_.ignored;
    return std::nullopt;
  }
  RequireFields(s, 10, where);
  const std::int64_t tod = TimeOfDayNs(s.fields[0], where);
  const int quality = s.fields[5].empty() ? 0 : SmallInt(s.fields[5], "quality", where);
  if (quality < 0 || quality > 8) throw InputError(where, "bad fix quality " + s.fields[5]);
  const double heading = heading_deg_;
  heading_deg_ = GnssFix::kNaN;
  if (quality == 0 || s.fields[1].empty() || s.fields[3].empty()) {
    ++counters_.no_fix;
    return std::nullopt;
  }
  GnssFix fix;
  fix.latitude_deg = Angle(s.fields[1], s.fields[2], 90, where);
  fix.longitude_deg = Angle(s.fields[3], s.fields[4], 180, where);
  fix.quality = static_cast<FixQuality>(quality);
  fix.satellites = s.fields[6].empty() ? -1 : SmallInt(s.fields[6], "satellites", where);
  fix.hdop = OptionalNumber(s.fields[7], "HDOP", where);
  fix.altitude_msl_m = OptionalNumber(s.fields[8], "altitude", where);
  fix.geoid_separation_m = s.fields.size() > 10 && !s.fields[10].empty()
                               ? Number(s.fields[10], "geoid separation", where)
                               : 0.0;
  fix.heading_deg = heading;

  std::int64_t days = date_days_;
  const double tod_s = static_cast<double>(tod) * 1e-9;
  if (days < 0) {
    if (!options_.date_from_clock) {
      ++counters_.no_date;
      return std::nullopt;
    }
    const std::int64_t now_s = RealtimeNowNs() / kNanosPerSecond;
    days = now_s / kSecondsPerDay;
    date_tod_s_ = static_cast<double>(now_s % kSecondsPerDay);
  }
  // A GGA just after midnight may follow an RMC from before it, and back.
  if (tod_s < date_tod_s_ - kSecondsPerDay / 2) ++days;
  if (tod_s > date_tod_s_ + kSecondsPerDay / 2) --days;
  fix.time_ns = days * kSecondsPerDay * kNanosPerSecond + tod;

  if (velocity_time_ns_ < 0 ||
      std::llabs(fix.time_ns - velocity_time_ns_) <= options_.max_velocity_age_ns) {
    fix.speed_mps = speed_mps_;
    fix.course_deg = course_deg_;
  }
  if (velocity_time_ns_ < 0) velocity_time_ns_ = 0;  // consume the VTG
  double sigma = options_.sigma_by_quality_m[quality];
  if ((quality == 1 || quality == 2) && std::isfinite(fix.hdop)) sigma *= std::max(1.0, fix.hdop);
  fix.horizontal_sigma_m = sigma;
  ++counters_.fixes;
  return fix;
}

}  // namespace edgecarve
