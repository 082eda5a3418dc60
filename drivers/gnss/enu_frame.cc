#include "drivers/gnss/enu_frame.h"

#include <GeographicLib/Geocentric.hpp>
#include <GeographicLib/LocalCartesian.hpp>

#include <cmath>
#include <numbers>

namespace edgecarve {

struct EnuFrame::Impl {
  GeographicLib::LocalCartesian enu{GeographicLib::Geocentric::WGS84()};
};

EnuFrame::EnuFrame() : impl_(std::make_unique<Impl>()) {}
EnuFrame::EnuFrame(const GeoOrigin& origin) : EnuFrame() {
  if (origin.valid) Anchor(origin.latitude_deg, origin.longitude_deg, origin.altitude_m);
}
EnuFrame::~EnuFrame() = default;
EnuFrame::EnuFrame(EnuFrame&&) noexcept = default;
EnuFrame& EnuFrame::operator=(EnuFrame&&) noexcept = default;

void EnuFrame::Anchor(double latitude_deg, double longitude_deg, double height_m) {
  impl_->enu.Reset(latitude_deg, longitude_deg, height_m);
  origin_ = GeoOrigin{latitude_deg, longitude_deg, height_m, true};
}

Eigen::Vector3d EnuFrame::Forward(double latitude_deg, double longitude_deg,
                                  double height_m) const {
  Eigen::Vector3d p;
  impl_->enu.Forward(latitude_deg, longitude_deg, height_m, p.x(), p.y(), p.z());
  return p;
}

void EnuFrame::Reverse(const Eigen::Vector3d& enu, double* latitude_deg, double* longitude_deg,
                       double* height_m) const {
  impl_->enu.Reverse(enu.x(), enu.y(), enu.z(), *latitude_deg, *longitude_deg, *height_m);
}

double WrapAngle(double a) {
  a = std::remainder(a, 2 * std::numbers::pi);
  return a <= -std::numbers::pi ? a + 2 * std::numbers::pi : a;
}

double EnuYawFromHeadingDeg(double heading_deg) {
  return WrapAngle(std::numbers::pi / 2 - heading_deg * std::numbers::pi / 180.0);
}

}  // namespace edgecarve
