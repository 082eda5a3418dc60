// Sensor rig of the simulated vehicle and its KITTI calibration files.
//
// Frames: IMU x forward, y left, z up; Velodyne likewise; camera x right,
// y down, z forward. Every number the files hold is printed with 17
// significant digits, so the reader parses back exactly the doubles the
// renderer uses. The rig's own small mounting angles make the pose chain
// non-trivial (no axis is exactly aligned).
#pragma once

#include <Eigen/Core>

#include <string>

#include "core/common/camera.h"
#include "core/common/pose.h"

namespace edgecarve::sim {

struct Rig {
  PinholeIntrinsics intrinsics;                  // of the rectified camera 0 (P_rect_00)
  Rigid3d velo_from_imu = Rigid3d::Identity();   // calib_imu_to_velo
  Rigid3d cam0_from_velo = Rigid3d::Identity();  // calib_velo_to_cam
  Eigen::Matrix3d r_rect_00 = Eigen::Matrix3d::Identity();
  double imu_height_m = 0.0;  // IMU above the road when the vehicle is level

  // The reader's chain: inv(velo_from_imu) * inv(cam0_from_velo) * inv(R_rect_00).
  Rigid3d ImuFromCamera() const;
  Rigid3d ImuFromVelodyne() const { return velo_from_imu.inverse(); }
};

// The simulated rig with the given rectified intrinsics, its camera centre
// `camera_height_m` above the road.
Rig MakeRig(const PinholeIntrinsics& intrinsics, double camera_height_m);

std::string CalibCamToCamText(const Rig& rig);
std::string CalibImuToVeloText(const Rig& rig);
std::string CalibVeloToCamText(const Rig& rig);

// A double as printed into the output files and parsed back (exact with 17 digits).
double Printed(double value);
// "%.16e" of the value (17 significant digits).
std::string FormatExact(double value);

}  // namespace edgecarve::sim
