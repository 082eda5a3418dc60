#include "core/common/geo.h"

#include <cmath>

namespace edgecarve {

std::string GeoOrigin::Check() const {
  if (!valid) return {};
  if (!(std::isfinite(latitude_deg) && std::abs(latitude_deg) <= 90.0)) {
    return "latitude must be within [-90, 90] degrees";
  }
  if (!(std::isfinite(longitude_deg) && std::abs(longitude_deg) <= 180.0)) {
    return "longitude must be within [-180, 180] degrees";
  }
  if (!std::isfinite(altitude_m)) return "altitude must be finite";
  return {};
}

}  // namespace edgecarve
