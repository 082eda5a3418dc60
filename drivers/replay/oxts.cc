#include "drivers/replay/oxts.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/common/error.h"

namespace edgecarve {
namespace {

constexpr int kOxtsFieldCount = 30;

std::vector<std::string_view> SplitWhitespace(std::string_view line) {
  std::vector<std::string_view> tokens;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > start) tokens.push_back(line.substr(start, i - start));
  }
  return tokens;
}

double ParseDouble(std::string_view token, int field, const std::string& where) {
  const std::string text(token);
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || errno == ERANGE) {
    throw InputError(
        where, "OXTS field " + std::to_string(field + 1) + " is not a number: '" + text + "'");
  }
  return value;
}

}  // namespace

std::array<double, 30> OxtsRecord::AsFields() const {
  return {lat_deg,
          lon_deg,
          alt_m,
          roll,
          pitch,
          yaw,
          vn,
          ve,
          vf,
          vl,
          vu,
          ax,
          ay,
          az,
          af,
          al,
          au,
          wx,
          wy,
          wz,
          wf,
          wl,
          wu,
          pos_accuracy,
          vel_accuracy,
          static_cast<double>(navstat),
          static_cast<double>(numsats),
          static_cast<double>(posmode),
          static_cast<double>(velmode),
          static_cast<double>(orimode)};
}

OxtsRecord ParseOxtsLine(std::string_view line, const std::string& where) {
  const auto tokens = SplitWhitespace(line);
  if (static_cast<int>(tokens.size()) != kOxtsFieldCount) {
    throw InputError(where, "OXTS record has " + std::to_string(tokens.size()) +
                                " fields, expected " + std::to_string(kOxtsFieldCount));
  }
  std::array<double, kOxtsFieldCount> f{};
  for (int i = 0; i < kOxtsFieldCount; ++i) f[i] = ParseDouble(tokens[i], i, where);
  for (int i = 0; i < 6; ++i) {
    if (!std::isfinite(f[i])) {
      throw InputError(where, "OXTS pose field " + std::to_string(i + 1) + " is not finite");
    }
  }
  if (std::abs(f[0]) > 90.0 || std::abs(f[1]) > 180.0) {
    throw InputError(where, "OXTS latitude/longitude out of range");
  }
  // The status fields become ints; a value outside int's range (or NaN)
  // would make that conversion undefined.
  for (int i = 25; i < kOxtsFieldCount; ++i) {
    if (!(std::abs(f[i]) <= 1e9)) {
      throw InputError(where, "OXTS status field " + std::to_string(i + 1) + " is out of range");
    }
  }
  OxtsRecord r;
  r.lat_deg = f[0];
  r.lon_deg = f[1];
  r.alt_m = f[2];
  r.roll = f[3];
  r.pitch = f[4];
  r.yaw = f[5];
  r.vn = f[6];
  r.ve = f[7];
  r.vf = f[8];
  r.vl = f[9];
  r.vu = f[10];
  r.ax = f[11];
  r.ay = f[12];
  r.az = f[13];
  r.af = f[14];
  r.al = f[15];
  r.au = f[16];
  r.wx = f[17];
  r.wy = f[18];
  r.wz = f[19];
  r.wf = f[20];
  r.wl = f[21];
  r.wu = f[22];
  r.pos_accuracy = f[23];
  r.vel_accuracy = f[24];
  r.navstat = static_cast<int>(f[25]);
  r.numsats = static_cast<int>(f[26]);
  r.posmode = static_cast<int>(f[27]);
  r.velmode = static_cast<int>(f[28]);
  r.orimode = static_cast<int>(f[29]);
  return r;
}

std::string FormatOxtsLine(const OxtsRecord& record) {
  const auto fields = record.AsFields();
  std::string line;
  char buffer[64];
  for (int i = 0; i < kOxtsFieldCount; ++i) {
    if (i >= 25) {
      std::snprintf(buffer, sizeof buffer, "%d", static_cast<int>(fields[i]));
    } else {
      // 17 significant digits round-trip a double exactly.
      std::snprintf(buffer, sizeof buffer, "%.17g", fields[i]);
    }
    if (i > 0) line += ' ';
    line += buffer;
  }
  return line;
}

}  // namespace edgecarve
