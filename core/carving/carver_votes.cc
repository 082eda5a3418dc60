// Ray walks and the exact vote bookkeeping (invariant in carver_impl_internal.h).
#include <algorithm>
#include <cassert>

#include "core/carving/carver_impl_internal.h"

namespace edgecarve {

using carving_internal::WalkStep;

std::uint32_t Carver::Impl::NewRay(std::uint32_t camera_slot, std::uint32_t point_slot) {
  std::uint32_t slot;
  if (!free_rays_.empty()) {
    slot = free_rays_.back();
    free_rays_.pop_back();
  } else {
    slot = static_cast<std::uint32_t>(rays_.size());
    rays_.emplace_back();
  }
  RayRecord& ray = rays_[slot];
  ray.camera = camera_slot;
  ray.point = point_slot;
  ++ray.generation;
  ++ray.incarnation;
  ray.state = RayState::kIdle;
  cameras_[camera_slot].rays.push_back((static_cast<std::uint64_t>(slot) << 32) | ray.incarnation);
  ++live_rays_;
  return slot;
}

// Untraces (if traced) and frees the record. The caller removes the slot from
// the point's and camera's lists.
void Carver::Impl::DeleteRay(std::uint32_t ray_slot) {
  if (rays_[ray_slot].state == RayState::kTraced) UntraceRay(ray_slot);
  RayRecord& ray = rays_[ray_slot];
  ++ray.generation;
  ray.state = RayState::kFree;
  free_rays_.push_back(ray_slot);
  --live_rays_;
}

Cell Carver::Impl::CameraCell(CameraRecord& camera, Cell hint) {
  if (camera.cache_epoch != epoch_) {
    camera.cached_cell = carving_internal::LocatePerturbed(dt_, camera.center, hint);
    camera.cache_epoch = epoch_;
  }
  return camera.cached_cell;
}

bool Carver::Impl::WalkRay(const RayRecord& ray, std::vector<WalkStep>* path) const {
  const CameraRecord& camera = cameras_[ray.camera];
  const PointRecord& point = points_[ray.point];
  Cell start = camera.cached_cell;
  if (camera.cache_epoch != epoch_) {
    start = carving_internal::LocatePerturbed(dt_, camera.center, point.vertex->cell());
  }
  return carving_internal::WalkToVertex(dt_, start, camera.center, point.vertex, path);
}

bool Carver::Impl::CameraEntryLive(std::uint64_t entry) const {
  const auto slot = static_cast<std::uint32_t>(entry >> 32);
  const auto inc = static_cast<std::uint32_t>(entry & 0xFFFFFFFFU);
  return slot < rays_.size() && rays_[slot].incarnation == inc &&
         rays_[slot].state != RayState::kFree;
}

bool Carver::Impl::RayEntryLive(std::uint64_t entry) const {
  const auto slot = static_cast<std::uint32_t>(entry >> 32);
  const auto gen = static_cast<std::uint32_t>(entry & kEntryGenerationMask);
  return slot < rays_.size() && (rays_[slot].generation & kEntryGenerationMask) == gen &&
         rays_[slot].state == RayState::kTraced;
}

void Carver::Impl::CompactRayList(Cell cell) {
  auto& list = cell->info().rays;
  list.erase(std::remove_if(list.begin(), list.end(),
                            [this](std::uint64_t e) { return !RayEntryLive(e); }),
             list.end());
}

void Carver::Impl::AddVote(Cell cell, std::int64_t delta) {
  carving_internal::CellInfo& info = cell->info();
  info.vote += delta;
  assert(info.vote >= 0);
  if (delta > 0 && info.dirty_stamp != update_counter_) {
    info.dirty_stamp = update_counter_;
    dirty_.push_back(cell);
  }
}

void Carver::Impl::ApplyPath(const std::vector<WalkStep>& path, int sign, std::uint64_t ray_entry) {
  const std::size_t n = path.size();
  for (std::size_t k = 0; k < n; ++k) {
    const WalkStep& step = path[k];
    const Cell c = step.cell;
    AddVote(c, sign * w1_);
    if (sign > 0) {
      ++c->info().traversals;
      auto& list = c->info().rays;
      if (list.size() >= 2 * static_cast<std::size_t>(c->info().traversals) + 8) {
        CompactRayList(c);
      }
      list.push_back(ray_entry | EntryStepCode(step.entry, step.exit));
    } else {
      assert(c->info().traversals > 0);
      --c->info().traversals;
    }
    // Inverse cone: lateral neighbours of the cells strictly between the
    // camera cell and the point's cell, then their other neighbours.
    if (k == 0 || k + 1 == n) continue;
    SpreadStep(c, step.entry, step.exit, sign);
  }
}

void Carver::Impl::SpreadStep(Cell c, int entry, int exit, int sign) {
  if (w2_ == 0 && w3_ == 0) return;
  for (int j = 0; j < 4; ++j) {
    if (j == entry || j == exit) continue;
    const Cell lateral = c->neighbor(j);
    if (dt_.is_infinite(lateral)) continue;
    if (w2_ != 0) AddVote(lateral, sign * w2_);
    if (w3_ == 0) continue;
    const int back = lateral->index(c);
    for (int l = 0; l < 4; ++l) {
      if (l == back) continue;
      const Cell second = lateral->neighbor(l);
      if (!dt_.is_infinite(second)) AddVote(second, sign * w3_);
    }
  }
}

bool Carver::Impl::TraceRay(std::uint32_t ray_slot) {
  RayRecord& ray = rays_[ray_slot];
  assert(ray.state == RayState::kIdle);
  CameraRecord& camera = cameras_[ray.camera];
  const PointRecord& point = points_[ray.point];
  static thread_local std::vector<WalkStep> path;
  const Cell start = CameraCell(camera, point.vertex->cell());
  if (!carving_internal::WalkToVertex(dt_, start, camera.center, point.vertex, &path)) {
    ++stats_.walk_failures;
    return false;
  }
  ray.state = RayState::kTraced;
  const std::uint64_t entry =
      (static_cast<std::uint64_t>(ray_slot) << 32) | (ray.generation & kEntryGenerationMask);
  ApplyPath(path, +1, entry);
  stats_.cells_traversed += path.size();
  return true;
}

void Carver::Impl::UntraceRay(std::uint32_t ray_slot) {
  RayRecord& ray = rays_[ray_slot];
  assert(ray.state == RayState::kTraced);
  CameraRecord& camera = cameras_[ray.camera];
  const PointRecord& point = points_[ray.point];
  static thread_local std::vector<WalkStep> path;
  const Cell start = CameraCell(camera, point.vertex->cell());
  const bool ok = carving_internal::WalkToVertex(dt_, start, camera.center, point.vertex, &path);
  assert(ok);
  (void)ok;
  ApplyPath(path, -1, 0);
  stats_.cells_traversed += path.size();
  ++stats_.rays_untraced;
  ray.state = RayState::kIdle;
  ++ray.generation;  // makes its entries in the cells' ray lists stale
}

// Rays with a contribution on a cell of `destroyed`: those traversing one,
// and those whose ICH spreading (known from the entry/exit facets stored
// with each ray-list entry) reaches one. All are re-walked: untraced in the
// unchanged triangulation, retraced after the change. (Redoing only the
// spreading of the affected steps of rays whose path survives would save
// little: on street data > 90% of affected rays traverse a destroyed cell.)
AffectedRays Carver::Impl::CollectAffectedRays(const std::vector<Cell>& destroyed) {
  AffectedRays out;
  if (destroyed.empty()) return out;
  const std::uint32_t stamp = NewStamp();
  const std::uint32_t ray_mark = stamp;
  std::vector<Cell> ring;
  for (const Cell& c : destroyed) {
    if (c->info().stamp == stamp) continue;
    c->info().stamp = stamp;
    ring.push_back(c);
  }
  // Contributions reach two facet steps (w2, w3) from a traversed cell.
  const int steps = (w2_ == 0 && w3_ == 0) ? 0 : (w3_ == 0 ? 1 : 2);
  std::size_t begin = 0;
  for (int s = 0; s < steps; ++s) {
    const std::size_t end = ring.size();
    for (std::size_t k = begin; k < end; ++k) {
      for (int i = 0; i < 4; ++i) {
        const Cell n = ring[k]->neighbor(i);
        if (n->info().stamp == stamp || dt_.is_infinite(n)) continue;
        n->info().stamp = stamp;
        ring.push_back(n);
      }
    }
    begin = end;
  }
  const std::uint32_t doomed = NewStamp();
  for (const Cell& c : destroyed) c->info().stamp2 = doomed;
  auto spreads_into_doomed = [&](const Cell& c, int entry, int exit) {
    for (int j = 0; j < 4; ++j) {
      if (j == entry || j == exit) continue;
      const Cell lateral = c->neighbor(j);
      if (dt_.is_infinite(lateral)) continue;
      if (lateral->info().stamp2 == doomed) return true;
      if (steps < 2) continue;
      for (int l = 0; l < 4; ++l) {
        const Cell second = lateral->neighbor(l);
        if (second != c && !dt_.is_infinite(second) && second->info().stamp2 == doomed) {
          return true;
        }
      }
    }
    return false;
  };
  // Rays traversing a doomed cell.
  for (const Cell& c : destroyed) {
    if (c->info().stamp2 != doomed) continue;
    for (std::uint64_t e : c->info().rays) {
      if (!RayEntryLive(e)) continue;
      const auto slot = static_cast<std::uint32_t>(e >> 32);
      if (rays_[slot].mark == ray_mark) continue;
      rays_[slot].mark = ray_mark;
      out.full.push_back(slot);
    }
  }
  if (steps > 0) {
    for (const Cell& c : ring) {
      if (c->info().stamp2 == doomed) continue;
      for (std::uint64_t e : c->info().rays) {
        if (!RayEntryLive(e)) continue;
        const auto slot = static_cast<std::uint32_t>(e >> 32);
        if (rays_[slot].mark == ray_mark) continue;
        const int code = static_cast<int>((e >> kEntryCodeShift) & 0x3F);
        const int entry = (code >> 3) - 1;
        const int exit = (code & 7) - 1;
        if (entry < 0 || exit < 0) continue;  // first and last cells do not spread
        if (spreads_into_doomed(c, entry, exit)) {
          rays_[slot].mark = ray_mark;
          out.full.push_back(slot);
        }
      }
    }
  }
  // Deterministic order (slots and ids are allocated deterministically).
  std::sort(out.full.begin(), out.full.end());
  return out;
}

void Carver::Impl::UndoAffected(const AffectedRays& affected) {
  for (std::uint32_t r : affected.full) {
    if (rays_[r].state == RayState::kTraced) UntraceRay(r);
  }
}

void Carver::Impl::RedoAffected(const AffectedRays& affected) {
  for (std::uint32_t r : affected.full) {
    if (rays_[r].state == RayState::kIdle && TraceRay(r)) ++stats_.rays_retraced;
  }
}

}  // namespace edgecarve
