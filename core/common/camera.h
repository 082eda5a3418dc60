// Pinhole camera model of rectified images.
//
// Pixel convention: (u, v) with u to the right and v down, the centre of the
// top-left pixel at (0, 0), as in OpenCV and KITTI's P_rect matrices. Camera
// frame: x right, y down, z forward (optical axis).
#pragma once

#include <Eigen/Core>

#include <optional>
#include <string>

namespace edgecarve {

struct PinholeIntrinsics {
  double fx = 0.0;  // focal length, pixels
  double fy = 0.0;  // focal length, pixels
  double cx = 0.0;  // principal point, pixels
  double cy = 0.0;  // principal point, pixels
  int width = 0;    // image width, pixels
  int height = 0;   // image height, pixels

  // Empty string when valid, else the reason.
  void Check() const;  // throws OptionError

  Eigen::Matrix3d K() const;
  // Projects a point in the camera frame; nullopt when z <= 0.
  std::optional<Eigen::Vector2d> Project(const Eigen::Vector3d& point_in_camera) const;
  // Unit-depth ray (z = 1) through a pixel.
  Eigen::Vector3d Unproject(const Eigen::Vector2d& pixel) const;
  bool Contains(const Eigen::Vector2d& pixel) const;
};

}  // namespace edgecarve
