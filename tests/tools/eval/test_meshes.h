// Meshes made for the evaluation tests.
#pragma once

#include <Eigen/Core>

#include <vector>

#include "core/mesh/triangle_mesh.h"

namespace edgecarve::eval::testing {

// A height field over the points: the mean height of each occupied
// cell_m x cell_m cell, two triangles (counter-clockwise seen from above)
// for every 2 x 2 block of occupied cells.
TriangleMesh HeightFieldMesh(const std::vector<Eigen::Vector3d>& points, double cell_m);

// Axis-aligned square [x0, x1] x [y0, y1] at height z, split into n x n
// cells of two triangles each, normals up.
TriangleMesh Square(double x0, double x1, double y0, double y1, double z, int n);

}  // namespace edgecarve::eval::testing
