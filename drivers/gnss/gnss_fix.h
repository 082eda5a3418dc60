// A GNSS position fix as the pose layer consumes it, whatever the receiver
// protocol (NMEA 0183, gpsd JSON).
#pragma once

#include <cstdint>
#include <limits>
#include <string>

#include "core/common/time.h"

namespace edgecarve {

// NMEA GGA fix quality; gpsd's TPV "status" is mapped onto it.
enum class FixQuality : int {
  kNone = 0,
  kGps = 1,
  kDgps = 2,
  kPps = 3,
  kRtkFixed = 4,
  kRtkFloat = 5,
  kDeadReckoning = 6,
  kManual = 7,
  kSimulated = 8,
};

const char* ToString(FixQuality quality);

struct GnssFix {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

  TimestampNs time_ns = 0;  // UTC of the fix epoch, ns since the Unix epoch
  double latitude_deg = 0, longitude_deg = 0;
  double altitude_msl_m = kNaN;   // above mean sea level (geoid)
  double geoid_separation_m = 0;  // geoid above the WGS84 ellipsoid
  FixQuality quality = FixQuality::kNone;
  int satellites = -1;
  double hdop = kNaN;
  double speed_mps = kNaN;           // over ground, from RMC/VTG or TPV
  double course_deg = kNaN;          // over ground, true north, clockwise
  double heading_deg = kNaN;         // true heading (HDT, dual antenna), clockwise from north
  double horizontal_sigma_m = kNaN;  // 1-sigma, from the receiver or the quality table

  // Ellipsoidal height, what GeographicLib expects: MSL altitude + separation.
  double EllipsoidalHeight() const { return altitude_msl_m + geoid_separation_m; }
};

}  // namespace edgecarve
