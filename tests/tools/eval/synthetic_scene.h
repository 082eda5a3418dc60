// A downward-looking camera over the origin, for tests without a drive.
#pragma once

#include "core/common/camera.h"
#include "tools/eval/ground_truth.h"

namespace edgecarve::eval::testing {

inline PinholeIntrinsics DownCameraIntrinsics() { return {50.0, 50.0, 49.5, 49.5, 100, 100}; }

// Camera at (x, y, height) looking straight down (image x = east).
inline CameraView DownCamera(double x, double y, double height) {
  CameraView view;
  Eigen::Matrix3d rotation;
  rotation.col(0) = Eigen::Vector3d(1, 0, 0);
  rotation.col(1) = Eigen::Vector3d(0, -1, 0);
  rotation.col(2) = Eigen::Vector3d(0, 0, -1);
  view.world_from_camera.linear() = rotation;
  view.world_from_camera.translation() = Eigen::Vector3d(x, y, height);
  view.camera_from_world = view.world_from_camera.inverse();
  return view;
}

inline GroundTruth GroundTruthOf(std::vector<Eigen::Vector3d> points) {
  GroundTruth gt;
  gt.points = std::move(points);
  gt.raw_points = gt.points.size();
  gt.views = {DownCamera(0, 0, 10)};
  gt.intrinsics = DownCameraIntrinsics();
  gt.origin = {49.0, 8.4, 110.0, true};
  gt.source = "velodyne";
  gt.max_range_m = 30.0;
  return gt;
}

}  // namespace edgecarve::eval::testing
