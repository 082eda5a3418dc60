#include "core/mesh/mesh_topology.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <numeric>
#include <sstream>
#include <tuple>
#include <utility>

namespace edgecarve {
namespace {

// Relative area below which a triangle counts as degenerate: squared
// double-area against the squared longest edge, far below any real sliver.
constexpr double kZeroAreaRelative = 1e-12;

class DisjointSets {
 public:
  explicit DisjointSets(std::size_t n) : parent_(n) {
    std::iota(parent_.begin(), parent_.end(), 0);
  }
  std::size_t Find(std::size_t i) {
    while (parent_[i] != i) {
      parent_[i] = parent_[parent_[i]];
      i = parent_[i];
    }
    return i;
  }
  void Union(std::size_t a, std::size_t b) {
    a = Find(a);
    b = Find(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);
  }
  std::size_t Roots() {
    std::size_t roots = 0;
    for (std::size_t i = 0; i < parent_.size(); ++i) roots += Find(i) == i ? 1 : 0;
    return roots;
  }

 private:
  std::vector<std::size_t> parent_;
};

struct EdgeUse {
  std::uint32_t low = 0;
  std::uint32_t high = 0;
  bool forward = false;  // traversed low -> high
  std::uint32_t triangle = 0;
};

bool IsZeroArea(const TriangleMesh& mesh, const std::array<std::uint32_t, 3>& t) {
  const Eigen::Vector3d& a = mesh.vertices[t[0]];
  const Eigen::Vector3d& b = mesh.vertices[t[1]];
  const Eigen::Vector3d& c = mesh.vertices[t[2]];
  const double cross = (b - a).cross(c - a).squaredNorm();
  const double longest =
      std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
  return cross <= kZeroAreaRelative * longest * longest;
}

}  // namespace

bool TopologyReport::IsManifold() const {
  return non_manifold_edges == 0 && non_manifold_vertices == 0 && invalid_indices == 0 &&
         repeated_index_triangles == 0;
}

bool TopologyReport::IsOrientedManifold() const { return IsManifold() && inconsistent_edges == 0; }

std::string TopologyReport::Summary() const {
  std::ostringstream out;
  out << vertices << " vertices, " << triangles << " triangles, " << components << " components, "
      << boundary_edges << " boundary edges, " << non_manifold_edges << " non-manifold edges, "
      << non_manifold_vertices << " non-manifold vertices, " << inconsistent_edges
      << " inconsistent edges, " << degenerate_triangles << " degenerate triangles, "
      << invalid_indices << " invalid indices, " << unreferenced_vertices
      << " unreferenced vertices ("
      << (IsOrientedManifold()
              ? "oriented manifold"
              : (IsManifold() ? "manifold, not consistently oriented" : "not manifold"))
      << ")";
  return out.str();
}

TopologyReport AnalyzeTopology(const TriangleMesh& mesh) {
  TopologyReport report;
  report.triangles = mesh.triangles.size();
  const std::size_t vertex_count = mesh.vertices.size();

  std::vector<std::uint32_t> valid;  // triangles taking part in the edge analysis
  valid.reserve(mesh.triangles.size());
  std::vector<bool> referenced(vertex_count, false);
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    bool indices_ok = true;
    for (const std::uint32_t v : tri) {
      if (v >= vertex_count) {
        ++report.invalid_indices;
        indices_ok = false;
      } else {
        referenced[v] = true;
      }
    }
    if (!indices_ok) continue;
    if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) {
      ++report.degenerate_triangles;
      ++report.repeated_index_triangles;
      continue;
    }
    if (IsZeroArea(mesh, tri)) ++report.degenerate_triangles;
    valid.push_back(static_cast<std::uint32_t>(t));
  }
  report.vertices =
      static_cast<std::uint64_t>(std::count(referenced.begin(), referenced.end(), true));
  report.unreferenced_vertices = vertex_count - report.vertices;

  // Edges: sort every use so that the uses of one edge are adjacent.
  std::vector<EdgeUse> uses;
  uses.reserve(valid.size() * 3);
  for (std::size_t k = 0; k < valid.size(); ++k) {
    const auto& tri = mesh.triangles[valid[k]];
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t from = tri[e];
      const std::uint32_t to = tri[(e + 1) % 3];
      uses.push_back(
          {std::min(from, to), std::max(from, to), from < to, static_cast<std::uint32_t>(k)});
    }
  }
  std::sort(uses.begin(), uses.end(), [](const EdgeUse& a, const EdgeUse& b) {
    return std::tie(a.low, a.high, a.triangle) < std::tie(b.low, b.high, b.triangle);
  });
  DisjointSets components(valid.size());
  for (auto group = uses.begin(); group != uses.end();) {
    const auto group_end = std::find_if(group, uses.end(), [&](const EdgeUse& use) {
      return use.low != group->low || use.high != group->high;
    });
    const auto count = group_end - group;
    ++report.edges;
    if (count == 1) ++report.boundary_edges;
    if (count >= 3) ++report.non_manifold_edges;
    if (count == 2 && group->forward == (group + 1)->forward) ++report.inconsistent_edges;
    for (auto other = group + 1; other != group_end; ++other) {
      components.Union(group->triangle, other->triangle);
    }
    group = group_end;
  }
  report.components = components.Roots();

  // Fans: around each vertex, link its triangles that share an edge at it;
  // one group means a single fan (disc or half-disc), more a pinch.
  struct Corner {
    std::uint32_t vertex;
    std::uint32_t triangle;  // index into `valid`
  };
  std::vector<Corner> corners;
  corners.reserve(valid.size() * 3);
  for (std::size_t k = 0; k < valid.size(); ++k) {
    for (const std::uint32_t v : mesh.triangles[valid[k]]) {
      corners.push_back({v, static_cast<std::uint32_t>(k)});
    }
  }
  std::sort(corners.begin(), corners.end(), [](const Corner& a, const Corner& b) {
    return std::tie(a.vertex, a.triangle) < std::tie(b.vertex, b.triangle);
  });
  std::vector<std::pair<std::uint32_t, std::uint32_t>> spokes;  // (other vertex, local triangle)
  for (std::size_t i = 0; i < corners.size();) {
    std::size_t j = i;
    while (j < corners.size() && corners[j].vertex == corners[i].vertex) ++j;
    const std::uint32_t v = corners[i].vertex;
    spokes.clear();
    for (std::size_t k = i; k < j; ++k) {
      for (const std::uint32_t w : mesh.triangles[valid[corners[k].triangle]]) {
        if (w != v) spokes.emplace_back(w, static_cast<std::uint32_t>(k - i));
      }
    }
    std::sort(spokes.begin(), spokes.end());
    DisjointSets fans(j - i);
    for (std::size_t s = 1; s < spokes.size(); ++s) {
      if (spokes[s].first == spokes[s - 1].first)
        fans.Union(spokes[s].second, spokes[s - 1].second);
    }
    if (fans.Roots() > 1) ++report.non_manifold_vertices;
    i = j;
  }
  return report;
}

}  // namespace edgecarve
