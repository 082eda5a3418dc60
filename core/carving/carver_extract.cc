// Surface output: live mesh from the incrementally kept boundary facets.
#include <algorithm>
#include <numeric>

#include "core/carving/carver_impl_internal.h"

namespace edgecarve {
namespace {

using carving_internal::VertexKind;

std::uint64_t VertexKey(const Vertex& v) {
  // Steiner keys carry bit 63, point ids are < 2^63 (checked on input).
  return v->info().key;
}

std::uint32_t Find(std::vector<std::uint32_t>& parent, std::uint32_t x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];
    x = parent[x];
  }
  return x;
}

// Gives every extra fan of a vertex its own copy of the vertex, so a mesh
// with triangles removed (Steiner ones) stays a bordered 2-manifold.
void SplitFans(TriangleMesh* mesh) {
  const std::size_t nv = mesh->vertices.size();
  std::vector<std::vector<std::uint32_t>> incident(nv);
  for (std::uint32_t t = 0; t < mesh->triangles.size(); ++t) {
    for (std::uint32_t v : mesh->triangles[t]) incident[v].push_back(t);
  }
  std::vector<std::uint32_t> parent;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> other;  // (other vertex, local triangle)
  for (std::uint32_t v = 0; v < nv; ++v) {
    const auto& tris = incident[v];
    if (tris.size() < 2) continue;
    parent.resize(tris.size());
    std::iota(parent.begin(), parent.end(), 0U);
    other.clear();
    for (std::uint32_t k = 0; k < tris.size(); ++k) {
      for (std::uint32_t w : mesh->triangles[tris[k]]) {
        if (w != v) other.emplace_back(w, k);
      }
    }
    std::sort(other.begin(), other.end());
    for (std::size_t k = 1; k < other.size(); ++k) {
      if (other[k].first == other[k - 1].first) {
        parent[Find(parent, other[k].second)] = Find(parent, other[k - 1].second);
      }
    }
    std::vector<std::pair<std::uint32_t, std::uint32_t>> root_to_vertex;
    for (std::uint32_t k = 0; k < tris.size(); ++k) {
      const std::uint32_t root = Find(parent, k);
      std::uint32_t target = v;
      auto it = std::find_if(root_to_vertex.begin(), root_to_vertex.end(),
                             [root](const auto& p) { return p.first == root; });
      if (it != root_to_vertex.end()) {
        target = it->second;
      } else {
        if (!root_to_vertex.empty()) {
          target = static_cast<std::uint32_t>(mesh->vertices.size());
          mesh->vertices.push_back(mesh->vertices[v]);
        }
        root_to_vertex.emplace_back(root, target);
      }
      for (std::uint32_t& corner : mesh->triangles[tris[k]]) {
        if (corner == v) corner = target;
      }
    }
  }
}

}  // namespace

void Carver::Impl::FacetTriangle(Cell c, int i, std::array<Vertex, 3>* tri) const {
  int f[3];
  carving_internal::FacetTowardInside(i, f);
  for (int k = 0; k < 3; ++k) (*tri)[k] = c->vertex(f[k]);
}

void Carver::Impl::BuildMesh(const std::vector<std::array<Vertex, 3>>& triangles,
                             TriangleMesh* mesh) const {
  mesh->clear();
  std::unordered_map<std::uint64_t, std::uint32_t> index;
  index.reserve(triangles.size());
  for (const auto& tri : triangles) {
    if (options_.exclude_steiner_triangles &&
        std::any_of(tri.begin(), tri.end(),
                    [](const Vertex& v) { return v->info().kind == VertexKind::kSteiner; })) {
      continue;
    }
    std::array<std::uint32_t, 3> out;
    for (int k = 0; k < 3; ++k) {
      const auto [it, fresh] =
          index.emplace(VertexKey(tri[k]), static_cast<std::uint32_t>(mesh->vertices.size()));
      if (fresh) {
        const Point& p = tri[k]->point();
        mesh->vertices.emplace_back(p.x(), p.y(), p.z());
      }
      out[k] = it->second;
    }
    mesh->triangles.push_back(out);
  }
  // Needed even when nothing was dropped: a retirement seam through a vertex
  // leaves it with several fans in the live part.
  SplitFans(mesh);
}

void Carver::Impl::ExtractLiveMesh(TriangleMesh* mesh) const {
  // Ordered by (cell id, facet): the output does not depend on the order
  // the boundary list happens to be in.
  std::vector<std::pair<std::uint64_t, Cell>> facets;
  facets.reserve(boundary_facets_);
  for (const Cell& c : boundary_cells_) {
    for (int i = 0; i < 4; ++i) {
      if (c->info().boundary_mask & (1U << i)) {
        facets.emplace_back(c->info().id * 4 + static_cast<std::uint64_t>(i), c);
      }
    }
  }
  std::sort(facets.begin(), facets.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::array<Vertex, 3>> triangles(facets.size());
  for (std::size_t k = 0; k < facets.size(); ++k) {
    FacetTriangle(facets[k].second, static_cast<int>(facets[k].first & 3), &triangles[k]);
  }
  BuildMesh(triangles, mesh);
}

}  // namespace edgecarve
