#include "core/common/pose.h"

#include <cassert>
#include <cmath>

namespace edgecarve {

Rigid3d InterpolatePose(const StampedPose& a, const StampedPose& b, TimestampNs t) {
  assert(a.time_ns != b.time_ns);
  const double alpha =
      static_cast<double>(t - a.time_ns) / static_cast<double>(b.time_ns - a.time_ns);
  const Eigen::Quaterniond qa(a.world_from_camera.rotation());
  const Eigen::Quaterniond qb(b.world_from_camera.rotation());
  Rigid3d out = Rigid3d::Identity();
  out.linear() = qa.slerp(alpha, qb).normalized().toRotationMatrix();
  out.translation() =
      (1.0 - alpha) * a.world_from_camera.translation() + alpha * b.world_from_camera.translation();
  return out;
}

Eigen::Matrix3d RotationFromRollPitchYaw(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

bool IsValidRigid(const Rigid3d& transform) {
  if (!transform.matrix().allFinite()) return false;
  const Eigen::Matrix3d r = transform.linear();
  return (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-6 &&
         std::abs(r.determinant() - 1.0) < 1e-6;
}

double RotationAngleBetween(const Rigid3d& a, const Rigid3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

}  // namespace edgecarve
