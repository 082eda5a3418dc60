// Triangle surface in the world frame.
//
// Orientation: each triangle (a, b, c) is counter-clockwise seen from free
// space, so its normal (b - a) x (c - a) points toward free space. Only
// referenced vertices are stored.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <vector>

namespace edgecarve {

struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;                // point_in_world, metres
  std::vector<std::array<std::uint32_t, 3>> triangles;  // vertex indices

  bool empty() const { return triangles.empty(); }
  void clear() {
    vertices.clear();
    triangles.clear();
  }
};

}  // namespace edgecarve
