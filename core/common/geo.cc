#include "core/common/geo.h"

#include <cmath>

#include "core/common/options.h"

namespace edgecarve {

void GeoOrigin::Check() const {
  if (!valid) return;
  if (!(std::isfinite(latitude_deg) && std::abs(latitude_deg) <= 90.0)) {
    throw BadOption("latitude_deg", latitude_deg, "must be within [-90, 90] degrees");
  }
  if (!(std::isfinite(longitude_deg) && std::abs(longitude_deg) <= 180.0)) {
    throw BadOption("longitude_deg", longitude_deg, "must be within [-180, 180] degrees");
  }
  if (!std::isfinite(altitude_m)) throw BadOption("altitude_m", altitude_m, "must be finite");
}

}  // namespace edgecarve
