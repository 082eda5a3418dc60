// A rendered test scene with exact geometry: a textured wall at constant
// depth, a textured square moving vertically in front of it (the "moving
// car"), and a camera translating sideways with known poses.
#pragma once

#include <cstdint>

#include "core/common/camera.h"
#include "core/common/image.h"
#include "core/common/pose.h"

namespace edgecarve::testing {

struct SyntheticScene {
  double wall_z_m = 12.0;          // the wall is the plane z = wall_z_m (world)
  double texture_cell_m = 0.3;     // piecewise-constant texture cell size
  double camera_step_m = 0.15;     // sideways camera motion per frame (world +x)
  double patch_z_m = 7.0;          // the moving square's plane
  double patch_half_size_m = 1.0;  // half side of the square
  double patch_step_m = 0.4;       // its vertical motion per frame (world +y)
  bool with_patch = true;
  int supersampling = 3;  // samples per pixel side (anti-aliased edges)

  PinholeIntrinsics Intrinsics() const;
  Rigid3d WorldFromCamera(int frame) const;
  Frame Render(int frame) const;
  // True when a world point lies on the static wall (within tolerance).
  double DistanceToWall(const Eigen::Vector3d& point_in_world) const;
};

}  // namespace edgecarve::testing
