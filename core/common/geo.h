// Geodetic origin of a local ENU world frame.
#pragma once

#include <string>

namespace edgecarve {

// WGS84 geodetic anchor of a drive's world frame. Every mesh carries it so
// that maps from different runs and restarts line up.
struct GeoOrigin {
  double latitude_deg = 0.0;
  double longitude_deg = 0.0;
  double altitude_m = 0.0;  // ellipsoidal height
  bool valid = false;       // false for sources without a geodetic frame

  void Check() const;  // throws OptionError
};

}  // namespace edgecarve
