// Ray walks and the exact vote bookkeeping (invariant in carver_impl_internal.h).
#include <Eigen/Core>

#include <algorithm>
#include <cassert>
#include <cmath>

#include "core/carving/carver_impl_internal.h"

namespace edgecarve {

using carving_internal::RayWalker;
using carving_internal::WalkStep;

std::uint32_t Carver::Impl::NewRay(std::uint32_t camera_slot, std::uint32_t point_slot) {
  const std::uint32_t slot = TakeSlot(&rays_, &free_rays_);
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

bool Carver::Impl::WalkFromCamera(const RayRecord& ray, std::vector<WalkStep>* path) {
  CameraRecord& camera = cameras_[ray.camera];
  const PointRecord& point = points_[ray.point];
  const Cell start = CameraCell(camera, point.vertex->cell());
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

void Carver::Impl::MarkDirty(Cell cell) {
  carving_internal::CellInfo& info = cell->info();
  if (info.dirty_stamp == update_counter_) return;
  info.dirty_stamp = update_counter_;
  dirty_.push_back(cell);
}

std::int64_t Carver::Impl::Vote(Cell x) const {
  const carving_internal::CellInfo& info = x->info();
  std::int64_t vote = w1_ * info.traversals;
  if (w2_ == 0 && w3_ == 0) return vote;
  for (int j = 0; j < 4; ++j) {
    const Cell n = x->neighbor(j);
    if (dt_.is_infinite(n)) continue;
    // n spreads w2 into x across their common facet...
    vote += w2_ * n->info().lateral[n->index(x)];
    if (w3_ == 0) continue;
    // ...and every other neighbour c of n spreading into n passes w3 on to x.
    for (int l = 0; l < 4; ++l) {
      const Cell c = n->neighbor(l);
      if (c == x || dt_.is_infinite(c)) continue;
      vote += w3_ * c->info().lateral[c->index(n)];
    }
  }
  return vote;
}

std::uint64_t Carver::Impl::Inflow(Cell n) const {
  std::uint64_t in = 0;
  for (int l = 0; l < 4; ++l) {
    const Cell c = n->neighbor(l);
    if (!dt_.is_infinite(c)) in += c->info().lateral[c->index(n)];
  }
  return in;
}

// Equal to Vote(): two cells share at most one facet, so x is exactly one of
// n's neighbours and its term in Inflow(n) is x's lateral count across the
// facet it shares with n (facet j). Integer sums: the order does not matter.
std::int64_t Carver::Impl::VoteFromInflow(Cell x, bool memo) const {
  const carving_internal::CellInfo& info = x->info();
  std::int64_t vote = w1_ * info.traversals;
  if (w2_ == 0 && w3_ == 0) return vote;
  for (int j = 0; j < 4; ++j) {
    const Cell n = x->neighbor(j);
    if (dt_.is_infinite(n)) continue;
    carving_internal::CellInfo& ni = n->info();
    vote += w2_ * ni.lateral[n->index(x)];
    if (w3_ == 0) continue;
    std::uint64_t in;
    if (!memo) {
      in = Inflow(n);
    } else if (ni.inflow_epoch == vote_epoch_) {
      in = ni.inflow_cache;
    } else {
      in = Inflow(n);
      ni.inflow_cache = in;
      ni.inflow_epoch = vote_epoch_;
    }
    vote += w3_ * static_cast<std::int64_t>(in - info.lateral[j]);
  }
  return vote;
}

std::int64_t Carver::Impl::CachedVote(Cell x) const {
  carving_internal::CellInfo& info = x->info();
  if (info.vote_epoch != vote_epoch_) {
    info.vote_cache = VoteFromInflow(x, true);
    info.vote_epoch = vote_epoch_;
  }
  return info.vote_cache;
}

bool Carver::Impl::Spreads(const WalkStep& step, const Point& ray_point) const {
  if ((w2_ == 0 && w3_ == 0) || step.entry < 0 || step.exit < 0) return false;
  if (cone_stop_squared_m2_ == 0.0) return true;
  for (int i = 0; i < 4; ++i) {
    if (CGAL::squared_distance(step.cell->vertex(i)->point(), ray_point) < cone_stop_squared_m2_) {
      return false;
    }
  }
  return true;
}

void Carver::Impl::ApplyPath(const std::vector<WalkStep>& path, int sign, std::uint32_t ray_slot,
                             std::uint64_t ray_entry) {
  const Point& ray_point = points_[rays_[ray_slot].point].vertex->point();
  for (const WalkStep& step : path) {
    const Cell c = step.cell;
    carving_internal::CellInfo& info = c->info();
    const bool spreads = Spreads(step, ray_point);
    if (sign > 0) {
      // Whether a cell was traversed decides whether it may change (memo of
      // the several-at-once steps at its vertices).
      if (++info.traversals == 1) TouchVertices(c);
      auto& list = info.rays;
      if (list.size() >= 2 * static_cast<std::size_t>(info.traversals) + 8) CompactRayList(c);
      list.push_back(ray_entry | EntryStepCode(step.entry, step.exit));
      MarkDirty(c);
      if (spreads && spread_marks_dirty_) MarkSpreadDirty(c, step.entry, step.exit);
    } else {
      assert(info.traversals > 0);
      if (--info.traversals == 0) TouchVertices(c);
    }
    if (!spreads) continue;
    for (int j = 0; j < 4; ++j) {
      if (j == step.entry || j == step.exit) continue;
      assert(sign > 0 || info.lateral[j] > 0);
      info.lateral[j] += static_cast<std::uint32_t>(sign);
    }
  }
}

// Only needed when a cell can become free without being traversed itself
// (require_traversal off, or a threshold above one traversal's w1).
void Carver::Impl::MarkSpreadDirty(Cell c, int entry, int exit) {
  for (int j = 0; j < 4; ++j) {
    if (j == entry || j == exit) continue;
    const Cell lateral = c->neighbor(j);
    if (dt_.is_infinite(lateral)) continue;
    MarkDirty(lateral);
    if (w3_ == 0) continue;
    for (int l = 0; l < 4; ++l) {
      const Cell second = lateral->neighbor(l);
      if (second != c && !dt_.is_infinite(second)) MarkDirty(second);
    }
  }
}

bool Carver::Impl::TraceRay(std::uint32_t ray_slot) {
  RayRecord& ray = rays_[ray_slot];
  assert(ray.state == RayState::kIdle);
  std::vector<WalkStep>& path = scratch_.trace_path;
  if (!WalkFromCamera(ray, &path)) {
    ++stats_.walk_failures;
    return false;
  }
  ray.state = RayState::kTraced;
  const std::uint64_t entry =
      (static_cast<std::uint64_t>(ray_slot) << 32) | (ray.generation & kEntryGenerationMask);
  ApplyPath(path, +1, ray_slot, entry);
  stats_.cells_traversed += path.size();
  return true;
}

// TraceRay for each idle ray of `rays`, in that order.
void Carver::Impl::TraceRays(const std::vector<std::uint32_t>& rays, std::uint64_t* traced) {
  for (const std::uint32_t slot : rays) {
    if (rays_[slot].state == RayState::kIdle && TraceRay(slot)) ++*traced;
  }
}

void Carver::Impl::UntraceRay(std::uint32_t ray_slot) {
  RayRecord& ray = rays_[ray_slot];
  assert(ray.state == RayState::kTraced);
  std::vector<WalkStep>& path = scratch_.untrace_path;
  const bool ok = WalkFromCamera(ray, &path);
  assert(ok);
  (void)ok;
  ApplyPath(path, -1, ray_slot, 0);
  stats_.cells_traversed += path.size();
  ++stats_.rays_untraced;
  ray.state = RayState::kIdle;
  ++ray.generation;  // makes its entries in the cells' ray lists stale
}

// The steps of live rays on a cell of `destroyed` (a ray's counts live on
// the cells it crosses; the spreading is evaluated from the current
// neighbours, so rays that only spread into destroyed cells need nothing).
// Each such ray's runs of consecutive destroyed steps are subtracted now and
// walked again by RetraceAround once the cells are replaced.
AffectedRays Carver::Impl::UntraceAround(const std::vector<Cell>& destroyed) {
  AffectedRays out;
  if (destroyed.empty()) return out;
  const std::uint32_t doomed = NewStamp();
  std::vector<Cell> doomed_cells;
  for (const Cell& c : destroyed) {
    if (c->info().stamp2 == doomed) continue;
    c->info().stamp2 = doomed;
    doomed_cells.push_back(c);
  }
  // Group the touches by ray with per-ray linked lists (no sort): rays in
  // the order first met, which is deterministic.
  constexpr std::uint32_t kEnd = carving_internal::kNoSlot;
  std::vector<RayTouch> touches;
  std::vector<std::uint32_t> next_touch;
  std::vector<std::uint32_t> order;
  const std::uint32_t group_stamp = NewStamp();
  for (const Cell& c : doomed_cells) {
    for (std::uint64_t e : c->info().rays) {
      if (!RayEntryLive(e)) continue;
      const auto slot = static_cast<std::uint32_t>(e >> 32);
      RayRecord& ray = rays_[slot];
      if (ray.group_stamp != group_stamp) {
        ray.group_stamp = group_stamp;
        ray.group_head = kEnd;
        order.push_back(slot);
      }
      const int code = static_cast<int>((e >> kEntryCodeShift) & 0x3F);
      next_touch.push_back(ray.group_head);
      ray.group_head = static_cast<std::uint32_t>(touches.size());
      touches.push_back({slot, c, (code >> 3) - 1, (code & 7) - 1});
    }
  }
  std::vector<RayTouch> group;
  for (std::uint32_t slot : order) {
    group.clear();
    for (std::uint32_t k = rays_[slot].group_head; k != kEnd; k = next_touch[k]) {
      group.push_back(touches[k]);
    }
    if (!PlanLocalRetrace(group.data(), group.size(), doomed, &out.local)) {
      UntraceRay(slot);
      out.full.push_back(slot);
    }
  }
  return out;
}

// Splits one ray's touching steps into runs of consecutive steps (a step's
// successor is the neighbour across its exit facet), records for each run
// where RetraceAround resumes and stops, and subtracts the runs. Between runs
// the path crosses unchanged cells whose contributions stay. False (nothing
// changed) when the touches do not chain into runs: the caller untraces the
// ray entirely.
bool Carver::Impl::PlanLocalRetrace(const RayTouch* touches, std::size_t count,
                                    std::uint32_t doomed_stamp, std::vector<LocalRetrace>* plans) {
  // Every step of the ray on a destroyed cell is a touch, so the path's
  // neighbour across a step's entry or exit facet is a touch exactly when it
  // is destroyed.
  auto doomed = [&](const Cell& cell) { return cell->info().stamp2 == doomed_stamp; };
  auto find = [&](const Cell& cell) -> std::ptrdiff_t {
    for (std::size_t k = 0; k < count; ++k) {
      if (touches[k].cell == cell) return static_cast<std::ptrdiff_t>(k);
    }
    return -1;
  };
  std::vector<WalkStep>& run = scratch_.plan_run;
  std::vector<WalkStep>& all_runs = scratch_.plan_all_runs;
  all_runs.clear();
  const std::size_t first_plan = plans->size();
  for (std::size_t k = 0; k < count; ++k) {
    const RayTouch& head = touches[k];
    if (head.entry >= 0 && doomed(head.cell->neighbor(head.entry))) continue;  // not a run start
    LocalRetrace plan;
    plan.ray = head.ray;
    if (head.entry < 0) {
      plan.resume = LocalRetrace::Resume::kAtCamera;
    } else if (head.cell->info().stamp2 == doomed_stamp) {
      // The step before the run is unchanged: resume through its exit facet.
      plan.resume = LocalRetrace::Resume::kThroughFacet;
      plan.resume_cell = head.cell->neighbor(head.entry);
      plan.resume_facet = plan.resume_cell->index(head.cell);
    } else {
      plan.resume = LocalRetrace::Resume::kInCell;
      plan.resume_cell = head.cell;
      plan.resume_facet = head.entry;
    }
    run.clear();
    std::ptrdiff_t at = static_cast<std::ptrdiff_t>(k);
    while (at >= 0 && run.size() <= count) {
      const RayTouch& step = touches[at];
      run.push_back(
          {step.cell, static_cast<std::int8_t>(step.entry), static_cast<std::int8_t>(step.exit)});
      if (step.exit < 0) break;
      const Cell next = step.cell->neighbor(step.exit);
      if (!doomed(next)) {
        plan.stop = next;
        plan.stop_entry = next->index(step.cell);
        break;
      }
      at = find(next);
      if (at < 0) break;  // caught below: the runs do not cover the touches
    }
    plans->push_back(plan);
    all_runs.insert(all_runs.end(), run.begin(), run.end());
  }
  if (all_runs.size() != count) {  // a cycle or a gap: inconsistent ray lists
    plans->resize(first_plan);
    return false;
  }
  SubtractSteps(all_runs, touches[0].ray, true, doomed_stamp);
  ++stats_.rays_untraced;
  return true;
}

// Removes the steps' contributions and their ray-list entries (cells about
// to be destroyed, stamp2 == doomed_stamp when skip_doomed, keep theirs:
// they go with them).
void Carver::Impl::SubtractSteps(const std::vector<WalkStep>& path, std::uint32_t ray_slot,
                                 bool skip_doomed, std::uint32_t doomed_stamp) {
  const std::uint32_t generation = rays_[ray_slot].generation & kEntryGenerationMask;
  for (const WalkStep& step : path) {
    if (skip_doomed && step.cell->info().stamp2 == doomed_stamp) continue;
    auto& list = step.cell->info().rays;
    for (std::size_t k = 0; k < list.size(); ++k) {
      const std::uint64_t e = list[k];
      if (static_cast<std::uint32_t>(e >> 32) == ray_slot &&
          (e & kEntryGenerationMask) == generation) {
        list[k] = list.back();
        list.pop_back();
        break;
      }
    }
  }
  ApplyPath(path, -1, ray_slot, 0);
  stats_.cells_traversed += path.size();
}

void Carver::Impl::AddSteps(const std::vector<WalkStep>& path, std::uint32_t ray_slot) {
  const std::uint64_t entry = (static_cast<std::uint64_t>(ray_slot) << 32) |
                              (rays_[ray_slot].generation & kEntryGenerationMask);
  ApplyPath(path, +1, ray_slot, entry);
  stats_.cells_traversed += path.size();
}

// Walks `ray` from `start` (entered by `entry`, -1: the camera cell) until
// the cell `stop` (excluded; null: none) or the ray's point, appending the
// steps to *path. Only reads the triangulation.
bool Carver::Impl::WalkSegment(const RayRecord& ray, Cell start, int entry, Cell stop,
                               std::vector<WalkStep>* path, bool* reached_stop) const {
  *reached_stop = false;
  if (start == Cell() || dt_.is_infinite(start)) return false;
  RayWalker walker(dt_, cameras_[ray.camera].center, points_[ray.point].vertex);
  walker.Start(start, entry);
  const std::size_t bound = path->size() + dt_.number_of_cells() + 1;
  while (path->size() < bound) {
    if (walker.cell() == stop) {
      *reached_stop = true;
      return true;
    }
    const RayWalker::Outcome outcome = walker.Step(path);
    if (outcome != RayWalker::Outcome::kWalking) return outcome == RayWalker::Outcome::kArrived;
  }
  return false;
}

// The old steps of `ray` outside its runs (still counted), walked in the
// current triangulation: from the camera, jumping over each run from its
// resume point to its stop.
bool Carver::Impl::WalkOutsideRuns(const RayRecord& ray, const LocalRetrace* runs,
                                   std::size_t count, std::vector<WalkStep>* path) {
  path->clear();
  RayWalker walker(dt_, cameras_[ray.camera].center, points_[ray.point].vertex);
  auto jump = [&](const LocalRetrace& run) {
    if (run.stop == Cell()) return false;
    walker.Start(run.stop, run.stop_entry);
    return true;
  };
  const LocalRetrace* at_camera = nullptr;
  for (std::size_t k = 0; k < count; ++k) {
    if (runs[k].resume == LocalRetrace::Resume::kAtCamera) at_camera = &runs[k];
  }
  if (at_camera != nullptr) {
    if (!jump(*at_camera)) return true;
  } else {
    const Cell start = CameraCell(cameras_[ray.camera], points_[ray.point].vertex->cell());
    if (start == Cell()) return false;
    walker.Start(start, -1);
  }
  const std::size_t bound = dt_.number_of_cells() + 1;
  while (path->size() < bound) {
    const Cell cell = walker.cell();
    const auto in = static_cast<std::int8_t>(walker.entry());
    const LocalRetrace* run = nullptr;
    for (std::size_t k = 0; k < count && run == nullptr; ++k) {
      if (runs[k].resume != LocalRetrace::Resume::kAtCamera && runs[k].resume_cell == cell) {
        run = &runs[k];
      }
    }
    if (run != nullptr) {
      if (run->resume == LocalRetrace::Resume::kThroughFacet) {
        path->push_back({cell, in, static_cast<std::int8_t>(run->resume_facet)});
      }
      if (!jump(*run)) return true;
      continue;
    }
    const RayWalker::Outcome outcome = walker.Step(path);
    if (outcome != RayWalker::Outcome::kWalking) return outcome == RayWalker::Outcome::kArrived;
  }
  return false;
}

// The runs of one ray (consecutive plans) are walked one after the other
// into one path, applied at once when every run ended where planned.
void Carver::Impl::RetraceAround(const AffectedRays& affected) {
  std::vector<WalkStep>& added = scratch_.retrace_added;
  std::vector<WalkStep>& path = scratch_.retrace_path;
  const std::vector<LocalRetrace>& plans = affected.local;
  for (std::size_t first = 0; first < plans.size();) {
    std::size_t last = first + 1;
    while (last < plans.size() && plans[last].ray == plans[first].ray) ++last;
    const std::uint32_t slot = plans[first].ray;
    RayRecord& ray = rays_[slot];
    added.clear();
    bool ok = true;
    bool same_end = true;
    for (std::size_t r = first; r < last && ok; ++r) {
      const LocalRetrace& plan = plans[r];
      Cell start;
      int entry = -1;
      switch (plan.resume) {
        case LocalRetrace::Resume::kAtCamera:
          start = CameraCell(cameras_[ray.camera], points_[ray.point].vertex->cell());
          break;
        case LocalRetrace::Resume::kInCell:
          start = plan.resume_cell;
          entry = plan.resume_facet;
          break;
        case LocalRetrace::Resume::kThroughFacet:
          start = plan.resume_cell->neighbor(plan.resume_facet);
          entry = start->index(plan.resume_cell);
          break;
      }
      bool reached_stop = false;
      ok = WalkSegment(ray, start, entry, plan.stop, &added, &reached_stop);
      // A new cell incident to the point can end the ray inside a run.
      if (plan.stop != Cell() && !reached_stop) same_end = false;
    }
    if (ok && same_end) {
      AddSteps(added, slot);
      ++stats_.rays_retraced;
    } else if (WalkOutsideRuns(ray, &plans[first], last - first, &path)) {
      // The path now ends earlier (or, never seen, a walk failed): remove
      // what is left of the old path and trace the ray from scratch.
      SubtractSteps(path, slot, false, 0);
      ray.state = RayState::kIdle;
      ++ray.generation;
      if (TraceRay(slot)) ++stats_.rays_retraced;
    } else {
      ++stats_.walk_failures;
      ray.state = RayState::kIdle;
      ++ray.generation;
    }
    first = last;
  }
  TraceRays(affected.full, &stats_.rays_retraced);
}

}  // namespace edgecarve
