#include "core/frontend/epipolar.h"

#include <cmath>
#include <limits>

namespace edgecarve {

Eigen::Matrix3d FundamentalFromPoses(const PinholeIntrinsics& intrinsics,
                                     const Rigid3d& world_from_camera_a,
                                     const Rigid3d& world_from_camera_b) {
  const Rigid3d b_from_a = world_from_camera_b.inverse() * world_from_camera_a;
  const Eigen::Vector3d t = b_from_a.translation();
  Eigen::Matrix3d t_cross;
  t_cross << 0.0, -t.z(), t.y(), t.z(), 0.0, -t.x(), -t.y(), t.x(), 0.0;
  const Eigen::Matrix3d essential = t_cross * b_from_a.linear();
  const Eigen::Matrix3d k_inv = intrinsics.K().inverse();
  return k_inv.transpose() * essential * k_inv;
}

double EpipolarDistance(const Eigen::Matrix3d& fundamental, const Eigen::Vector2d& pixel_a,
                        const Eigen::Vector2d& pixel_b) {
  const Eigen::Vector3d line = fundamental * pixel_a.homogeneous();
  const double norm = std::hypot(line.x(), line.y());
  if (!(norm > 0.0) || !std::isfinite(norm)) return std::numeric_limits<double>::infinity();
  return std::abs(line.dot(pixel_b.homogeneous())) / norm;
}

}  // namespace edgecarve
