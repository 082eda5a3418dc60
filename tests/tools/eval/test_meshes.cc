#include "tests/tools/eval/test_meshes.h"

#include <cmath>
#include <map>
#include <utility>

namespace edgecarve::eval::testing {

TriangleMesh HeightFieldMesh(const std::vector<Eigen::Vector3d>& points, double cell_m) {
  std::map<std::pair<long, long>, std::pair<double, int>> cells;  // sum of z, count
  for (const Eigen::Vector3d& p : points) {
    auto& cell =
        cells[{std::lround(std::floor(p.x() / cell_m)), std::lround(std::floor(p.y() / cell_m))}];
    cell.first += p.z();
    ++cell.second;
  }
  TriangleMesh mesh;
  std::map<std::pair<long, long>, std::uint32_t> vertex_of;
  for (const auto& [key, cell] : cells) {
    vertex_of[key] = static_cast<std::uint32_t>(mesh.vertices.size());
    mesh.vertices.emplace_back((key.first + 0.5) * cell_m, (key.second + 0.5) * cell_m,
                               cell.first / cell.second);
  }
  for (const auto& [key, v00] : vertex_of) {
    const auto v10 = vertex_of.find({key.first + 1, key.second});
    const auto v01 = vertex_of.find({key.first, key.second + 1});
    const auto v11 = vertex_of.find({key.first + 1, key.second + 1});
    if (v10 == vertex_of.end() || v01 == vertex_of.end() || v11 == vertex_of.end()) continue;
    mesh.triangles.push_back({v00, v10->second, v11->second});
    mesh.triangles.push_back({v00, v11->second, v01->second});
  }
  return mesh;
}

TriangleMesh Square(double x0, double x1, double y0, double y1, double z, int n) {
  TriangleMesh mesh;
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      mesh.vertices.emplace_back(x0 + (x1 - x0) * i / n, y0 + (y1 - y0) * j / n, z);
    }
  }
  auto at = [n](int i, int j) { return static_cast<std::uint32_t>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      mesh.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      mesh.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  }
  return mesh;
}

}  // namespace edgecarve::eval::testing
