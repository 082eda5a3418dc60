// Rigid transforms and stamped poses.
//
// Naming: `a_from_b` maps coordinates in frame b to frame a, so
// point_in_world = world_from_camera * point_in_camera. The world frame of a
// drive is local ENU metres (x east, y north, z up) at the drive's GeoOrigin,
// unless the source defines its own (KITTI odometry: the poses file's frame).
#pragma once

#include <Eigen/Geometry>

#include "core/common/time.h"

namespace edgecarve {

using Rigid3d = Eigen::Isometry3d;

struct StampedPose {
  TimestampNs time_ns = 0;
  Rigid3d world_from_camera = Rigid3d::Identity();
};

// Interpolates between two poses at time t (linear in translation, slerp in
// rotation). t outside [a.time_ns, b.time_ns] extrapolates linearly; callers
// bound how far. Requires a.time_ns != b.time_ns.
Rigid3d InterpolatePose(const StampedPose& a, const StampedPose& b, TimestampNs t);

// Rotation R = Rz(yaw) * Ry(pitch) * Rx(roll), angles in radians.
Eigen::Matrix3d RotationFromRollPitchYaw(double roll, double pitch, double yaw);

// True when all entries are finite and the rotation is orthonormal to 1e-6.
bool IsValidRigid(const Rigid3d& transform);

// Angle of the relative rotation between a and b, radians.
double RotationAngleBetween(const Rigid3d& a, const Rigid3d& b);

}  // namespace edgecarve
