// KITTI OXTS records (oxts/data/NNNNNNNNNN.txt: one line of 30 numbers).
#pragma once

#include <array>
#include <string>
#include <string_view>

#include "core/common/time.h"

namespace edgecarve {

struct OxtsRecord {
  TimestampNs time_ns = 0;
  double lat_deg = 0, lon_deg = 0, alt_m = 0;     // WGS84, ellipsoidal height per the devkit
  double roll = 0, pitch = 0, yaw = 0;            // rad; yaw 0 = east, counter-clockwise
  double vn = 0, ve = 0, vf = 0, vl = 0, vu = 0;  // m/s
  double ax = 0, ay = 0, az = 0, af = 0, al = 0, au = 0;  // m/s^2
  double wx = 0, wy = 0, wz = 0, wf = 0, wl = 0, wu = 0;  // rad/s
  double pos_accuracy = 0, vel_accuracy = 0;
  int navstat = 0, numsats = 0, posmode = 0, velmode = 0, orimode = 0;

  std::array<double, 30> AsFields() const;
};

// Parses one record line; `where` ("file:line") prefixes the message of the
// InputError thrown for a wrong field count or a non-numeric field.
OxtsRecord ParseOxtsLine(std::string_view line, const std::string& where);

// Formats a record as KITTI writes it (30 space-separated fields).
std::string FormatOxtsLine(const OxtsRecord& record);

}  // namespace edgecarve
