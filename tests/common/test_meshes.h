// Small meshes with known topology, shared by the mesh, snapshot and server
// tests. Header-only: TriangleMesh is a plain struct.
#pragma once

#include <Eigen/Core>

#include "core/mesh/triangle_mesh.h"

namespace edgecarve::testing {

// A closed tetrahedron translated by `offset`, oriented outwards
// (counter-clockwise seen from outside).
inline TriangleMesh Tetrahedron(const Eigen::Vector3d& offset = Eigen::Vector3d::Zero()) {
  TriangleMesh mesh;
  mesh.vertices = {offset + Eigen::Vector3d(0, 0, 0), offset + Eigen::Vector3d(1, 0, 0),
                   offset + Eigen::Vector3d(0, 1, 0), offset + Eigen::Vector3d(0, 0, 1)};
  mesh.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return mesh;
}

}  // namespace edgecarve::testing
