#include "tools/sim/rig.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace edgecarve::sim {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

std::string Join(const double* values, int n) {
  std::string out;
  for (int i = 0; i < n; ++i) {
    if (i > 0) out += ' ';
    out += FormatExact(values[i]);
  }
  return out;
}

std::string MatrixRow(const Eigen::Matrix3d& m) {
  const double values[9] = {m(0, 0), m(0, 1), m(0, 2), m(1, 0), m(1, 1),
                            m(1, 2), m(2, 0), m(2, 1), m(2, 2)};
  return Join(values, 9);
}

std::string VectorRow(const Eigen::Vector3d& v) {
  const double values[3] = {v.x(), v.y(), v.z()};
  return Join(values, 3);
}

Eigen::Matrix3d PrintedMatrix(const Eigen::Matrix3d& m) {
  Eigen::Matrix3d out;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out(r, c) = Printed(m(r, c));
  }
  return out;
}

Rigid3d PrintedRigid(const Eigen::Matrix3d& r, const Eigen::Vector3d& t) {
  Rigid3d out = Rigid3d::Identity();
  out.linear() = PrintedMatrix(r);
  out.translation() = Eigen::Vector3d(Printed(t.x()), Printed(t.y()), Printed(t.z()));
  return out;
}

}  // namespace

std::string FormatExact(double value) {
  char buffer[40];
  std::snprintf(buffer, sizeof(buffer), "%.16e", value);
  return buffer;
}

double Printed(double value) { return std::strtod(FormatExact(value).c_str(), nullptr); }

Rigid3d Rig::ImuFromCamera() const {
  Rigid3d cam_from_rect = Rigid3d::Identity();
  cam_from_rect.linear() = r_rect_00.transpose();
  return velo_from_imu.inverse() * cam0_from_velo.inverse() * cam_from_rect;
}

Rig MakeRig(const PinholeIntrinsics& intrinsics, double camera_height_m) {
  Rig rig;
  rig.intrinsics = intrinsics;
  rig.intrinsics.fx = Printed(intrinsics.fx);
  rig.intrinsics.fy = Printed(intrinsics.fy);
  rig.intrinsics.cx = Printed(intrinsics.cx);
  rig.intrinsics.cy = Printed(intrinsics.cy);

  // Velodyne on the roof, 0.62 m ahead of and 0.87 m above the IMU, mounted
  // with small residual angles.
  Rigid3d imu_from_velo = Rigid3d::Identity();
  imu_from_velo.linear() = RotationFromRollPitchYaw(0.21 * kDeg, -0.34 * kDeg, 0.17 * kDeg);
  imu_from_velo.translation() = Eigen::Vector3d(0.62, 0.04, 0.87);
  const Rigid3d velo_from_imu = imu_from_velo.inverse();
  rig.velo_from_imu = PrintedRigid(velo_from_imu.linear(), velo_from_imu.translation());

  // Camera 0.29 m ahead of and 0.12 m below the Velodyne; its axes are the
  // Velodyne's permuted (z forward, x right, y down) plus a small mount error.
  Eigen::Matrix3d velo_from_cam_axes;
  velo_from_cam_axes << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  Rigid3d velo_from_cam = Rigid3d::Identity();
  velo_from_cam.linear() =
      RotationFromRollPitchYaw(-0.12 * kDeg, 0.26 * kDeg, -0.31 * kDeg) * velo_from_cam_axes;
  velo_from_cam.translation() = Eigen::Vector3d(0.29, -0.02, -0.12);
  const Rigid3d cam_from_velo = velo_from_cam.inverse();
  rig.cam0_from_velo = PrintedRigid(cam_from_velo.linear(), cam_from_velo.translation());

  // Rectification turns the camera by a fraction of a degree, as in a real
  // stereo rig whose rectified frame is not the raw one.
  rig.r_rect_00 = PrintedMatrix((Eigen::AngleAxisd(0.28 * kDeg, Eigen::Vector3d::UnitX()) *
                                 Eigen::AngleAxisd(-0.19 * kDeg, Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(0.11 * kDeg, Eigen::Vector3d::UnitZ()))
                                    .toRotationMatrix());

  rig.imu_height_m = camera_height_m - rig.ImuFromCamera().translation().z();
  return rig;
}

std::string CalibCamToCamText(const Rig& rig) {
  const PinholeIntrinsics& k = rig.intrinsics;
  Eigen::Matrix3d kmat;
  kmat << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1;
  const double size[2] = {static_cast<double>(k.width), static_cast<double>(k.height)};
  const double distortion[5] = {0, 0, 0, 0, 0};
  const double projection[12] = {k.fx, 0, k.cx, 0, 0, k.fy, k.cy, 0, 0, 0, 1, 0};
  std::ostringstream out;
  out << "calib_time: edgecarve-sim\n";
  out << "corner_dist: " << FormatExact(0.1) << "\n";
  out << "S_00: " << Join(size, 2) << "\n";
  out << "K_00: " << MatrixRow(kmat) << "\n";
  out << "D_00: " << Join(distortion, 5) << "\n";
  out << "R_00: " << MatrixRow(Eigen::Matrix3d::Identity()) << "\n";
  out << "T_00: " << VectorRow(Eigen::Vector3d::Zero()) << "\n";
  out << "S_rect_00: " << Join(size, 2) << "\n";
  out << "R_rect_00: " << MatrixRow(rig.r_rect_00) << "\n";
  out << "P_rect_00: " << Join(projection, 12) << "\n";
  return out.str();
}

std::string CalibImuToVeloText(const Rig& rig) {
  std::ostringstream out;
  out << "calib_time: edgecarve-sim\n";
  out << "R: " << MatrixRow(rig.velo_from_imu.linear()) << "\n";
  out << "T: " << VectorRow(rig.velo_from_imu.translation()) << "\n";
  return out.str();
}

std::string CalibVeloToCamText(const Rig& rig) {
  std::ostringstream out;
  out << "calib_time: edgecarve-sim\n";
  out << "R: " << MatrixRow(rig.cam0_from_velo.linear()) << "\n";
  out << "T: " << VectorRow(rig.cam0_from_velo.translation()) << "\n";
  const double zero2[2] = {0, 0};
  out << "delta_f: " << Join(zero2, 2) << "\n";
  out << "delta_c: " << Join(zero2, 2) << "\n";
  return out.str();
}

}  // namespace edgecarve::sim
