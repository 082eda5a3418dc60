// Simulated 64-beam spinning lidar, ray cast against the exact scene
// triangles through a bounding volume hierarchy per mesh.
//
// The scan is instantaneous: every ray leaves from the Velodyne pose at the
// frame time (no rolling motion compensation is needed on the reader side).
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <vector>

#include "core/common/pose.h"
#include "tools/sim/scene.h"

namespace edgecarve::sim {

class Bvh {
 public:
  void Build(const SceneMesh& mesh);
  // Nearest hit with t in (1e-6, t_max]; sets *t and *triangle (mesh index).
  bool Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_max,
                 double* t, std::uint32_t* triangle) const;
  const Eigen::AlignedBox3d& Bounds() const { return bounds_; }

 private:
  struct Node {
    Eigen::AlignedBox3d box;
    std::uint32_t first = 0;   // leaves: first triangle of tris_; inner nodes: left child
    std::uint32_t second = 0;  // inner nodes: right child
    std::uint32_t count = 0;   // triangles of a leaf, 0 for inner nodes
  };
  struct Tri {
    Eigen::Vector3d v0, e1, e2;
    std::uint32_t index;
  };
  std::uint32_t BuildRange(std::uint32_t begin, std::uint32_t end,
                           std::vector<Eigen::Vector3d>* centroids);

  std::vector<Node> nodes_;
  std::vector<Tri> tris_;
  Eigen::AlignedBox3d bounds_;
};

struct LidarPoint {
  Eigen::Vector3f point_in_velodyne;
  float reflectance = 0.0f;
};

struct LidarTarget {
  const SceneMesh* mesh = nullptr;
  const Bvh* bvh = nullptr;
};

struct LidarOptions {
  int azimuth_steps = 1000;  // firings per revolution per beam
  double max_range_m = 120.0;
  double min_range_m = 0.9;  // returns closer than this (the car itself) are dropped
};

// Elevation of each of the 64 beams, degrees, from +2 down to -24.8.
const std::array<double, 64>& LidarElevationsDeg();

void ScanLidar(const LidarOptions& options, const std::vector<LidarTarget>& targets,
               const Rigid3d& world_from_velodyne, std::vector<LidarPoint>* points);

}  // namespace edgecarve::sim
