// What the front-end hands to the carving back-end once per keyframe.
//
// Cameras are identified by the sequence index of the frame they belong to;
// every camera a point lists appears in `cameras` of this or an earlier
// update. Points are new (the front-end never re-sends a point).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <vector>

#include "core/common/pose.h"
#include "core/common/time.h"

namespace edgecarve {

using CameraId = std::uint64_t;
using PointId = std::uint64_t;

struct MapCamera {
  CameraId id = 0;
  TimestampNs time_ns = 0;
  Rigid3d world_from_camera = Rigid3d::Identity();
};

struct MapPoint {
  PointId id = 0;
  Eigen::Vector3d point_in_world = Eigen::Vector3d::Zero();
  std::vector<CameraId> seen_by;  // ascending; the frames whose measurements were used
  float mean_reprojection_error_px = 0.0F;
};

struct MapUpdate {
  std::vector<MapCamera> cameras;  // new cameras, ascending id
  std::vector<MapPoint> points;    // new points
};

}  // namespace edgecarve
