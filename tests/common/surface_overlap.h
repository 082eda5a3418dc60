// Area measures of meshes for the tests that compare maps: total area, and
// the area one surface builds again over another (a restarted run carving
// what an earlier run already holds). Header-only; needs CGAL (AABB tree).
#pragma once

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <set>
#include <vector>

#include "core/mesh/triangle_mesh.h"

namespace edgecarve::testing {

inline double TriangleArea(const TriangleMesh& mesh, const std::array<std::uint32_t, 3>& t) {
  return 0.5 * (mesh.vertices[t[1]] - mesh.vertices[t[0]])
                   .cross(mesh.vertices[t[2]] - mesh.vertices[t[0]])
                   .norm();
}

inline double SurfaceArea(const TriangleMesh& mesh) {
  double area = 0.0;
  for (const auto& t : mesh.triangles) area += TriangleArea(mesh, t);
  return area;
}

// A triangle by its corner positions at float precision (as stored), in
// ascending order: equal for the same triangle in two meshes.
inline std::array<std::array<float, 3>, 3> CornerKey(const TriangleMesh& mesh,
                                                     const std::array<std::uint32_t, 3>& t) {
  std::array<std::array<float, 3>, 3> c;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d& p = mesh.vertices[t[i]];
    c[i] = {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())};
  }
  std::sort(c.begin(), c.end());
  return c;
}

// Area of the triangles of `mesh` that `other` does not hold but whose
// centroid lies within `reach` metres of it: surface built a second time
// over `other`.
inline double AreaBuiltAgain(const TriangleMesh& mesh, const TriangleMesh& other, double reach) {
  using K = CGAL::Simple_cartesian<double>;
  using Iterator = std::vector<K::Triangle_3>::const_iterator;
  using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, CGAL::AABB_triangle_primitive<K, Iterator>>>;
  auto point = [](const Eigen::Vector3d& p) { return K::Point_3(p.x(), p.y(), p.z()); };
  std::vector<K::Triangle_3> triangles;
  std::set<std::array<std::array<float, 3>, 3>> held;
  for (const auto& t : other.triangles) {
    triangles.emplace_back(point(other.vertices[t[0]]), point(other.vertices[t[1]]),
                           point(other.vertices[t[2]]));
    held.insert(CornerKey(other, t));
  }
  if (triangles.empty()) return 0.0;
  Tree tree(triangles.begin(), triangles.end());
  tree.accelerate_distance_queries();
  double area = 0.0;
  for (const auto& t : mesh.triangles) {
    if (held.count(CornerKey(mesh, t)) > 0) continue;
    const Eigen::Vector3d centroid =
        (mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]) / 3.0;
    if (tree.squared_distance(point(centroid)) <= reach * reach) area += TriangleArea(mesh, t);
  }
  return area;
}

}  // namespace edgecarve::testing
