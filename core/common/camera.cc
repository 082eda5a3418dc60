#include "core/common/camera.h"

#include <cmath>

#include "core/common/options.h"

namespace edgecarve {

void PinholeIntrinsics::Check() const {
  if (!Positive(fx)) throw BadOption("fx", fx, "focal length must be finite and positive");
  if (!Positive(fy)) throw BadOption("fy", fy, "focal length must be finite and positive");
  if (!Finite(cx)) throw BadOption("cx", cx, "principal point must be finite");
  if (!Finite(cy)) throw BadOption("cy", cy, "principal point must be finite");
  if (width <= 0) throw BadOption("width", width, "image size must be positive");
  if (height <= 0) throw BadOption("height", height, "image size must be positive");
}

Eigen::Matrix3d PinholeIntrinsics::K() const {
  Eigen::Matrix3d k;
  k << fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0;
  return k;
}

std::optional<Eigen::Vector2d> PinholeIntrinsics::Project(
    const Eigen::Vector3d& point_in_camera) const {
  if (!(point_in_camera.z() > 0.0)) return std::nullopt;
  const double inv_z = 1.0 / point_in_camera.z();
  return Eigen::Vector2d(fx * point_in_camera.x() * inv_z + cx,
                         fy * point_in_camera.y() * inv_z + cy);
}

Eigen::Vector3d PinholeIntrinsics::Unproject(const Eigen::Vector2d& pixel) const {
  return Eigen::Vector3d((pixel.x() - cx) / fx, (pixel.y() - cy) / fy, 1.0);
}

bool PinholeIntrinsics::Contains(const Eigen::Vector2d& pixel) const {
  return pixel.x() >= -0.5 && pixel.y() >= -0.5 && pixel.x() < width - 0.5 &&
         pixel.y() < height - 0.5;
}

}  // namespace edgecarve
