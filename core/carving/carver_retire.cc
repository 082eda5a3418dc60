// Retirement: freezing far space into the sink and releasing it.
//
// Seam rule: every cell sharing a vertex with a retired cell is locked (its
// O-status never changes again; vertices of retired cells carry
// near_retired, and new cells with such a vertex are born locked). The
// single-cell test of a changeable cell looks only at cells incident to its
// vertices, and a several-at-once step only changes changeable cells and
// checks the regularity of their vertices, so no test ever sees retired
// space, whose cells may be replaced by filler cells when vertices are
// removed. A boundary facet is emitted when its first cell retires; both its
// cells are frozen by then, so no later live mesh contains or contradicts it.
#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include "core/carving/carver_impl_internal.h"

namespace edgecarve {

using carving_internal::kInO;
using carving_internal::kLocked;
using carving_internal::kRetired;
using carving_internal::VertexKind;

std::uint64_t Carver::Impl::BucketKeyOf(const Point& p) const {
  const double s = options_.retire_bucket_m;
  auto field = [s](double v) {
    return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(v / s)) + (1 << 20)) &
           0x1FFFFF;
  };
  return (field(p.x()) << 42) | (field(p.y()) << 21) | field(p.z());
}

void Carver::Impl::BucketAdd(Vertex v) {
  if (!options_.retirement_enabled) return;
  buckets_[BucketKeyOf(v->point())].push_back(v);
}

void Carver::Impl::EmitAndRetire(const std::vector<Cell>& cells) {
  if (cells.empty()) return;
  const std::uint32_t batch = NewStamp();
  for (const Cell& c : cells) c->info().stamp = batch;
  std::vector<std::array<Vertex, 3>> triangles;
  for (const Cell& x : cells) {
    for (int i = 0; i < 4; ++i) {
      const Cell n = x->neighbor(i);
      const bool n_retired_before = (n->info().flags & kRetired) != 0;
      const bool n_in_batch = !dt_.is_infinite(n) && n->info().stamp == batch;
      if (InO(x) && !InO(n) && !n_retired_before) {
        triangles.emplace_back();
        FacetTriangle(x, i, &triangles.back());
      } else if (!InO(x) && InO(n) && !n_in_batch && !n_retired_before) {
        triangles.emplace_back();
        FacetTriangle(n, n->index(x), &triangles.back());
      }
    }
  }
  for (const Cell& x : cells) {
    x->info().flags |= kRetired;
    TouchVertices(x);
    if (InO(x)) --o_cells_;  // o_cells_ counts live O cells
  }
  for (const Cell& x : cells) {
    for (int i = 0; i < 4; ++i) {
      UpdateBoundaryFacet(x, i);
      const Cell n = x->neighbor(i);
      UpdateBoundaryFacet(n, n->index(x));
    }
  }
  stats_.cells_retired += cells.size();
  if (triangles.empty()) return;
  TriangleMesh chunk;
  BuildMesh(triangles, &chunk);
  stats_.triangles_emitted += chunk.triangles.size();
  if (sink_ != nullptr && !chunk.triangles.empty()) sink_->Append(chunk);
}

void Carver::Impl::LockAround(const std::vector<Cell>& retired) {
  std::vector<Cell> around;
  for (const Cell& c : retired) {
    for (int i = 0; i < 4; ++i) {
      const Vertex v = c->vertex(i);
      if (dt_.is_infinite(v) || v->info().near_retired) continue;
      v->info().near_retired = true;
      around.clear();
      dt_.incident_cells(v, std::back_inserter(around));
      for (const Cell& d : around) {
        if (dt_.is_infinite(d) || (d->info().flags & (kRetired | kLocked))) continue;
        d->info().flags |= kLocked;
        TouchVertices(d);
      }
    }
  }
}

void Carver::Impl::DeleteFarCameras(bool everything) {
  const double d2max = options_.retire_distance_m * options_.retire_distance_m;
  for (std::uint32_t slot = 0; slot < cameras_.size(); ++slot) {
    CameraRecord& cam = cameras_[slot];
    if (!cam.alive) continue;
    const Eigen::Vector3d c(cam.center.x(), cam.center.y(), cam.center.z());
    if (!everything && (c - newest_camera_).squaredNorm() <= d2max) continue;
    std::uint32_t released = 0;
    for (std::uint64_t entry : cam.rays) {
      if (!CameraEntryLive(entry)) continue;
      const auto r = static_cast<std::uint32_t>(entry >> 32);
      PointRecord& point = points_[rays_[r].point];
      point.rays.erase(std::remove(point.rays.begin(), point.rays.end(), r), point.rays.end());
      DeleteRay(r);
      if (!everything) {
        point.released.push_back(cam.id);
        ++released;
      }
    }
    if (released > 0) {
      ReleasedCamera& kept = released_cameras_[cam.id];
      kept.camera.id = cam.id;
      kept.camera.time_ns = cam.time_ns;
      kept.camera.world_from_camera.linear() = cam.world_from_camera_rotation;
      kept.camera.world_from_camera.translation() =
          Eigen::Vector3d(cam.center.x(), cam.center.y(), cam.center.z());
      kept.points += released;
    }
    camera_slots_.erase(cam.id);
    cam = CameraRecord();
    free_cameras_.push_back(slot);
  }
}

// Removing a connected block of vertices one at a time triangulates the
// shrinking hole again at every step. CGAL's remove_cluster fills the
// block's hole once, from a Delaunay triangulation of the whole hole
// boundary, which pays for blocks of about 16 vertices and more
// (docs/CARVING.md, "Removal by blocks"). A block
// is a set of `removable` vertices joined through `destroyed` cells (the
// stars of all of them; `removed_mark` in their visit stamps); blocks go in
// the order of their first vertex in `removable`.
void Carver::Impl::RemoveInBlocks(const std::vector<Vertex>& removable,
                                  const std::vector<Cell>& destroyed, std::uint32_t removed_mark) {
  constexpr std::size_t kMinBlockForCluster = 16;
  std::unordered_map<Vertex, std::uint32_t> index;
  for (std::uint32_t k = 0; k < removable.size(); ++k) index.emplace(removable[k], k);
  // Union-find whose root is the smallest index of its block.
  std::vector<std::uint32_t> parent(removable.size());
  std::iota(parent.begin(), parent.end(), 0U);
  auto root = [&](std::uint32_t k) {
    while (parent[k] != k) k = parent[k] = parent[parent[k]];
    return k;
  };
  for (const Cell& c : destroyed) {
    std::uint32_t first = carving_internal::kNoSlot;
    for (int i = 0; i < 4; ++i) {
      const Vertex w = c->vertex(i);
      if (w->info().visit != removed_mark) continue;
      const std::uint32_t r = root(index.at(w));
      if (first == carving_internal::kNoSlot) {
        first = r;
      } else if (r != first) {
        parent[std::max(r, first)] = std::min(r, first);
        first = std::min(r, first);
      }
    }
  }
  std::vector<std::uint32_t> block_of(removable.size());
  for (std::uint32_t k = 0; k < block_of.size(); ++k) block_of[k] = root(k);
  std::vector<std::uint32_t> order(removable.size());
  std::iota(order.begin(), order.end(), 0U);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return block_of[a] < block_of[b]; });
  std::vector<Vertex> block;
  for (std::size_t begin = 0; begin < order.size();) {
    std::size_t end = begin + 1;
    while (end < order.size() && block_of[order[end]] == block_of[order[begin]]) ++end;
    if (end - begin < kMinBlockForCluster) {
      for (std::size_t k = begin; k < end; ++k) dt_.remove(removable[order[k]]);
    } else {
      block.clear();
      for (std::size_t k = begin; k < end; ++k) block.push_back(removable[order[k]]);
      dt_.remove_cluster(block.begin(), block.end());
    }
    begin = end;
  }
}

void Carver::Impl::RemoveRetiredVertices(const std::vector<Vertex>& candidates,
                                         const std::vector<std::uint64_t>& bucket_keys) {
  std::vector<Cell> around;  // all_retired leaves v's star here
  auto all_retired = [&](const Vertex& v) {
    around.clear();
    dt_.incident_cells(v, std::back_inserter(around));
    return std::all_of(around.begin(), around.end(), [&](const Cell& c) {
      return dt_.is_infinite(c) || (c->info().flags & kRetired);
    });
  };
  bool queued = false;
  for (const Vertex& v : candidates) {
    if (!all_retired(v)) continue;
    v->info().doomed = true;
    removal_queue_.push_back(v);
    queued = true;
  }
  if (queued) {
    for (std::uint64_t key : bucket_keys) {
      auto& list = buckets_[key];
      list.erase(std::remove_if(list.begin(), list.end(),
                                [](const Vertex& v) { return v->info().doomed; }),
                 list.end());
      if (list.empty()) buckets_.erase(key);
    }
  }
  if (removal_queue_.empty()) return;
  const auto spread = static_cast<std::size_t>(options_.retire_removal_spread);
  const std::size_t quota = (removal_queue_.size() + spread - 1) / spread;
  // A queued vertex's filler cells may since have been destroyed by an
  // insertion, and their locked replacements are not retired: such a vertex
  // goes back to its bucket.
  std::vector<Vertex> removable;
  std::vector<Cell> destroyed;
  for (std::size_t i = 0; i < quota && !removal_queue_.empty(); ++i) {
    const Vertex v = removal_queue_.front();
    removal_queue_.pop_front();
    if (all_retired(v)) {
      removable.push_back(v);
      destroyed.insert(destroyed.end(), around.begin(), around.end());
    } else {
      v->info().doomed = false;
      BucketAdd(v);
    }
  }
  if (removable.empty()) return;
  // Rays of removed points go for good; rays through destroyed cells are
  // untraced now and retraced in the new cells.
  for (const Vertex& v : removable) {
    if (v->info().kind != VertexKind::kPoint) continue;
    PointRecord& pt = points_[v->info().slot];
    for (std::uint32_t r : pt.rays) DeleteRay(r);
    pt.rays.clear();
  }
  const AffectedRays affected = UntraceAround(destroyed);
  // The fillers' vertices are vertices of `destroyed` cells (the stars of
  // the removed vertices, taken before any removal).
  InvalidateCellCounts(destroyed);
  for (const Vertex& v : removable) {
    if (v->info().kind == VertexKind::kPoint) {
      FreePoint(v->info().slot);
    } else {
      steiner_keys_.erase(v->info().key);
    }
  }
  // The destroyed cells go, and the filler cells replacing them are not in
  // O. The vertices of destroyed cells that stay (the hole's boundary) are
  // listed in the order first met: every filler has one of them.
  const std::uint32_t removed_mark = NewStamp();
  for (const Vertex& v : removable) v->info().visit = removed_mark;
  const std::uint32_t boundary_mark = NewStamp();
  const std::uint32_t seen = NewStamp();
  std::vector<Vertex> hole_boundary;
  for (const Cell& c : destroyed) {
    if (c->info().stamp == seen) continue;
    c->info().stamp = seen;
    const bool in_o = InO(c);
    for (int i = 0; i < 4; ++i) {
      const Vertex w = c->vertex(i);
      if (in_o) --w->info().o_cells;
      if (dt_.is_infinite(w) || w->info().visit == removed_mark ||
          w->info().visit == boundary_mark) {
        continue;
      }
      w->info().visit = boundary_mark;
      hole_boundary.push_back(w);
    }
  }
  RemoveInBlocks(removable, destroyed, removed_mark);
  stats_.vertices_removed += removable.size();
  // The fillers are the cells CGAL created, with a default info (id 0).
  for (const Vertex& w : hole_boundary) {
    around.clear();
    dt_.incident_cells(w, std::back_inserter(around));
    for (const Cell& c : around) {
      if (c->info().id != 0) continue;
      c->info().id = next_cell_id_++;
      // Retired too when infinite: a facet already emitted between a
      // retired cell and a locked O cell may now face this cell.
      c->info().flags = kRetired;
    }
  }
  ++epoch_;
  RetraceAround(affected);
}

void Carver::Impl::Retire(bool everything) {
  if (!have_camera_) return;
  DeleteFarCameras(everything);
  const double d = options_.retire_distance_m;
  const double d2 = d * d;
  auto far = [&](const Point& p) {
    return everything || (Eigen::Vector3d(p.x(), p.y(), p.z()) - newest_camera_).squaredNorm() > d2;
  };
  // Deferred points that drifted out of reach are abandoned (counted).
  std::vector<std::uint32_t> keep;
  for (std::uint32_t slot : pending_) {
    if (far(points_[slot].position)) {
      ++stats_.deferred_dropped;
      FreePoint(slot);
    } else {
      keep.push_back(slot);
    }
  }
  pending_ = std::move(keep);
  std::vector<Candidate> keep_steiner;
  for (Candidate& c : pending_steiner_) {
    if (far(c.position)) {
      steiner_keys_.erase(c.steiner_key);
    } else {
      keep_steiner.push_back(std::move(c));
    }
  }
  pending_steiner_ = std::move(keep_steiner);

  // Far vertices, from the buckets lying entirely beyond the distance.
  const double s = options_.retire_bucket_m;
  std::vector<std::uint64_t> bucket_keys;
  for (const auto& [key, list] : buckets_) {
    const auto unpack = [](std::uint64_t f) {
      return static_cast<double>(static_cast<std::int64_t>(f & 0x1FFFFF) - (1 << 20));
    };
    const Eigen::Vector3d lo(unpack(key >> 42) * s, unpack(key >> 21) * s, unpack(key) * s);
    const Eigen::Vector3d hi = lo + Eigen::Vector3d::Constant(s);
    const Eigen::Vector3d nearest = newest_camera_.cwiseMax(lo).cwiseMin(hi);
    if (everything || (nearest - newest_camera_).squaredNorm() > d2) bucket_keys.push_back(key);
  }
  std::sort(bucket_keys.begin(), bucket_keys.end());
  std::vector<Vertex> far_vertices;
  for (std::uint64_t key : bucket_keys) {
    const auto& list = buckets_[key];
    far_vertices.insert(far_vertices.end(), list.begin(), list.end());
  }
  if (far_vertices.empty()) return;
  const std::uint32_t stamp = NewStamp();
  std::vector<Cell> to_retire;
  std::vector<Cell> around;
  for (const Vertex& v : far_vertices) {
    around.clear();
    dt_.incident_cells(v, std::back_inserter(around));
    for (const Cell& c : around) {
      if (dt_.is_infinite(c) || c->info().stamp == stamp) continue;
      c->info().stamp = stamp;
      if (c->info().flags & kRetired) continue;
      bool all_far = true;
      for (int i = 0; i < 4 && all_far; ++i) all_far = far(c->vertex(i)->point());
      if (all_far) to_retire.push_back(c);
    }
  }
  std::sort(to_retire.begin(), to_retire.end(),
            [](const Cell& a, const Cell& b) { return a->info().id < b->info().id; });
  EmitAndRetire(to_retire);
  LockAround(to_retire);
  if (everything) return;
  RemoveRetiredVertices(far_vertices, bucket_keys);
}

}  // namespace edgecarve
