// Exact nearest-distance queries against triangle meshes and point sets,
// through a bounding-volume hierarchy of axis-aligned boxes.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <limits>
#include <vector>

#include "core/mesh/triangle_mesh.h"

namespace edgecarve::eval {

// Closest point of triangle (a, b, c) to p, exact for any triangle,
// degenerate ones included (then the closest point of its segments).
Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, const Eigen::Vector3d& c);

struct NearestResult {
  double distance = 0.0;    // metres; infinity when the set is empty
  std::uint32_t index = 0;  // triangle or point index
  Eigen::Vector3d closest = Eigen::Vector3d::Zero();
};

// Static hierarchy over primitives given by their boxes; queries are
// read-only and may run from many threads at once.
class BoxTree {
 public:
  BoxTree() = default;
  // Distance from query point to primitive i, squared.
  using SquaredDistanceFn = double (*)(const void* context, std::uint32_t i,
                                       const Eigen::Vector3d& p, Eigen::Vector3d* closest);
  void Build(const std::vector<Eigen::AlignedBox3d>& boxes);
  NearestResult Nearest(const Eigen::Vector3d& p, const void* context, SquaredDistanceFn fn,
                        double max_distance) const;
  bool empty() const { return nodes_.empty(); }

 private:
  struct Node {
    Eigen::AlignedBox3d box;
    std::uint32_t first = 0;  // leaf: first slot in order_; inner: left child index
    std::uint32_t count = 0;  // leaf: number of primitives; 0 for inner nodes
    std::uint32_t right = 0;  // inner: right child index
  };
  std::uint32_t BuildNode(std::vector<Eigen::Vector3d>& centres, std::uint32_t first,
                          std::uint32_t count, const std::vector<Eigen::AlignedBox3d>& boxes);
  std::vector<Node> nodes_;
  std::vector<std::uint32_t> order_;
};

// Unsigned distance to the nearest triangle of a mesh (degenerate and
// repeated-index triangles included, invalid indices rejected). Keeps a
// reference: the mesh must outlive this object and stay unchanged.
class TriangleDistance {
 public:
  // Throws std::invalid_argument when a triangle has an out-of-range index.
  explicit TriangleDistance(const TriangleMesh& mesh);
  // Infinity when no triangle lies within max_distance.
  NearestResult Nearest(const Eigen::Vector3d& p,
                        double max_distance = std::numeric_limits<double>::infinity()) const;
  bool empty() const { return tree_.empty(); }

 private:
  const TriangleMesh& mesh_;
  BoxTree tree_;
};

// Distance to the nearest point of a set (kept by reference, as above).
class PointDistance {
 public:
  explicit PointDistance(const std::vector<Eigen::Vector3d>& points);
  NearestResult Nearest(const Eigen::Vector3d& p,
                        double max_distance = std::numeric_limits<double>::infinity()) const;
  bool empty() const { return tree_.empty(); }

 private:
  const std::vector<Eigen::Vector3d>& points_;
  BoxTree tree_;
};

}  // namespace edgecarve::eval
