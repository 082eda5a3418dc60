// Surface output: live mesh from the incrementally kept boundary facets.
#include <algorithm>
#include <numeric>
#include <unordered_map>

#include "core/carving/carver_impl_internal.h"

namespace edgecarve {
namespace {

using carving_internal::VertexKind;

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
  const std::size_t nt = mesh->triangles.size();
  // The triangles of each vertex in ascending order, as one array
  // (incident[start[v], start[v + 1])): one allocation instead of one per vertex.
  std::vector<std::uint32_t> start(nv + 1, 0);
  for (const auto& tri : mesh->triangles) {
    for (std::uint32_t v : tri) ++start[v + 1];
  }
  for (std::size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<std::uint32_t> incident(start[nv]);
  std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
  for (std::uint32_t t = 0; t < nt; ++t) {
    for (std::uint32_t v : mesh->triangles[t]) incident[fill[v]++] = t;
  }
  std::vector<std::uint32_t> parent;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> other;  // (other vertex, local triangle)
  std::vector<std::pair<std::uint32_t, std::uint32_t>> root_to_vertex;
  for (std::uint32_t v = 0; v < nv; ++v) {
    const std::uint32_t* tris = incident.data() + start[v];
    const std::uint32_t count = start[v + 1] - start[v];
    if (count < 2) continue;
    parent.resize(count);
    std::iota(parent.begin(), parent.end(), 0U);
    other.clear();
    for (std::uint32_t k = 0; k < count; ++k) {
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
    root_to_vertex.clear();
    for (std::uint32_t k = 0; k < count; ++k) {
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

// Sorts by key: LSD radix sort, 11-bit digits, as many passes as the
// largest key needs (std::sort took a quarter of the extraction). The keys
// are unique, so the order is the one std::sort gives.
void SortByKey(std::vector<std::pair<std::uint64_t, Cell>>* items) {
  constexpr int kDigitBits = 11;
  constexpr std::size_t kBuckets = std::size_t{1} << kDigitBits;
  std::uint64_t max_key = 0;
  for (const auto& item : *items) max_key = std::max(max_key, item.first);
  std::vector<std::pair<std::uint64_t, Cell>> sorted(items->size());
  std::vector<std::size_t> count(kBuckets);
  for (int shift = 0; shift < 64 && (max_key >> shift) != 0; shift += kDigitBits) {
    std::fill(count.begin(), count.end(), 0);
    for (const auto& item : *items) ++count[(item.first >> shift) & (kBuckets - 1)];
    std::size_t offset = 0;
    for (std::size_t& c : count) {
      const std::size_t n = c;
      c = offset;
      offset += n;
    }
    for (const auto& item : *items) sorted[count[(item.first >> shift) & (kBuckets - 1)]++] = item;
    items->swap(sorted);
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
  // Vertices are numbered in order of first use through a scratch index in
  // each vertex (reset first) instead of a hash map on the vertex key: the
  // keys of distinct vertices differ (point ids, Steiner grid keys), so the
  // numbering is the same.
  for (const auto& tri : triangles) {
    for (const Vertex& v : tri) v->info().mesh_index = carving_internal::kNoSlot;
  }
  mesh->triangles.reserve(triangles.size());
  for (const auto& tri : triangles) {
    if (options_.exclude_steiner_triangles &&
        std::any_of(tri.begin(), tri.end(),
                    [](const Vertex& v) { return v->info().kind == VertexKind::kSteiner; })) {
      continue;
    }
    std::array<std::uint32_t, 3> out;
    for (int k = 0; k < 3; ++k) {
      std::uint32_t& index = tri[k]->info().mesh_index;
      if (index == carving_internal::kNoSlot) {
        index = static_cast<std::uint32_t>(mesh->vertices.size());
        const Point& p = tri[k]->point();
        mesh->vertices.emplace_back(p.x(), p.y(), p.z());
      }
      out[k] = index;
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
  SortByKey(&facets);
  std::vector<std::array<Vertex, 3>> triangles(facets.size());
  for (std::size_t k = 0; k < facets.size(); ++k) {
    FacetTriangle(facets[k].second, static_cast<int>(facets[k].first & 3), &triangles[k]);
  }
  BuildMesh(triangles, mesh);
}

void Carver::Impl::ExtractFreeSpaceBoundary(TriangleMesh* mesh) const {
  // Diagnostic: the boundary between the free cells (in O, or free by the
  // vote rule) and the rest, manifold or not.
  auto free = [&](Cell c) { return InO(c) || CanJoin(c); };
  std::vector<std::array<Vertex, 3>> triangles;
  for (auto c = dt_.finite_cells_begin(); c != dt_.finite_cells_end(); ++c) {
    if (!free(c)) continue;
    for (int i = 0; i < 4; ++i) {
      if (free(c->neighbor(i))) continue;
      std::array<Vertex, 3> tri;
      FacetTriangle(c, i, &tri);
      triangles.push_back(tri);
    }
  }
  BuildMesh(triangles, mesh);
}

}  // namespace edgecarve

namespace edgecarve {

MapUpdate Carver::Impl::LiveInput(std::uint64_t* without_rays) const {
  MapUpdate input;
  for (const CameraRecord& cam : cameras_) {
    if (!cam.alive) continue;
    MapCamera out;
    out.id = cam.id;
    out.time_ns = cam.time_ns;
    out.world_from_camera.linear() = cam.world_from_camera_rotation;
    out.world_from_camera.translation() =
        Eigen::Vector3d(cam.center.x(), cam.center.y(), cam.center.z());
    input.cameras.push_back(out);
  }
  for (const auto& [id, kept] : released_cameras_) input.cameras.push_back(kept.camera);
  std::sort(input.cameras.begin(), input.cameras.end(),
            [](const MapCamera& a, const MapCamera& b) { return a.id < b.id; });
  std::uint64_t lost = 0;
  std::vector<Cell> around;
  // Retired: every cell around it is (it may not be queued for removal yet).
  auto retired = [&](const Vertex& v) {
    if (v->info().doomed) return true;
    if (!v->info().near_retired) return false;  // no retired cell around it
    around.clear();
    dt_.incident_cells(v, std::back_inserter(around));
    return std::all_of(around.begin(), around.end(), [&](const Cell& c) {
      return dt_.is_infinite(c) || (c->info().flags & carving_internal::kRetired) != 0;
    });
  };
  for (const PointRecord& rec : points_) {
    MapPoint out;
    if (rec.state == carving_internal::PointState::kPending) {
      out.seen_by = rec.cameras;
    } else if (rec.state == carving_internal::PointState::kInserted) {
      if (retired(rec.vertex)) continue;
      for (std::uint32_t r : rec.rays) out.seen_by.push_back(cameras_[rays_[r].camera].id);
      out.seen_by.insert(out.seen_by.end(), rec.released.begin(), rec.released.end());
    } else {
      continue;
    }
    if (out.seen_by.empty()) {
      ++lost;
      continue;
    }
    std::sort(out.seen_by.begin(), out.seen_by.end());
    out.id = rec.id;
    out.point_in_world = Eigen::Vector3d(rec.position.x(), rec.position.y(), rec.position.z());
    out.mean_reprojection_error_px = rec.mean_reprojection_error_px;
    input.points.push_back(std::move(out));
  }
  std::sort(input.points.begin(), input.points.end(),
            [](const MapPoint& a, const MapPoint& b) { return a.id < b.id; });
  if (without_rays != nullptr) *without_rays = lost;
  return input;
}

std::vector<MapUpdate> Carver::InCameraOrder(MapUpdate input, std::size_t cameras_per_update) {
  std::sort(input.cameras.begin(), input.cameras.end(),
            [](const MapCamera& a, const MapCamera& b) { return a.id < b.id; });
  const std::size_t per = std::max<std::size_t>(1, cameras_per_update);
  std::vector<MapUpdate> updates((input.cameras.size() + per - 1) / per);
  std::unordered_map<CameraId, std::size_t> index;
  for (std::size_t k = 0; k < input.cameras.size(); ++k) {
    index.emplace(input.cameras[k].id, k / per);
    updates[k / per].cameras.push_back(input.cameras[k]);
  }
  for (MapPoint& point : input.points) {
    std::size_t newest = 0;
    bool known = false;
    for (CameraId id : point.seen_by) {
      const auto it = index.find(id);
      if (it == index.end()) continue;
      newest = known ? std::max(newest, it->second) : it->second;
      known = true;
    }
    if (known) updates[newest].points.push_back(std::move(point));
  }
  return updates;
}

}  // namespace edgecarve
