#include "core/carving/carver.h"

#include <CGAL/iterator.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "core/carving/carver_impl_internal.h"
#include "core/carving/manifold_tests_internal.h"
#include "core/common/error.h"

namespace edgecarve {
namespace {

using carving_internal::kInO;
using carving_internal::kLocked;
using carving_internal::kNoSlot;
using carving_internal::kRetired;
using carving_internal::kVoteScale;
using carving_internal::VertexKind;

std::int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

std::int64_t VoteUnits(double votes) { return std::llround(votes * kVoteScale); }

constexpr std::int64_t kGridBias = 1 << 20;
constexpr std::uint64_t kSteinerBit = std::uint64_t{1} << 63;

std::uint64_t PackGrid(std::int64_t ix, std::int64_t iy, std::int64_t iz) {
  auto field = [](std::int64_t v) { return static_cast<std::uint64_t>(v + kGridBias) & 0x1FFFFF; };
  return kSteinerBit | (field(ix) << 42) | (field(iy) << 21) | field(iz);
}

bool Finite(const Eigen::Vector3d& v) { return v.allFinite(); }

// The kSum fields of one update into the running totals.
void AddCounts(const CarverStats& from, CarverStats* to) {
  EDGECARVE_CARVER_STATS_FIELDS(EDGECARVE_STATS_ADD)
}

}  // namespace

std::uint64_t InMemorySurfaceSink::triangle_count() const {
  std::uint64_t n = 0;
  for (const TriangleMesh& chunk : chunks_) n += chunk.triangles.size();
  return n;
}

Carver::Impl::Impl(const CarverOptions& options, RetiredSurfaceSink* sink)
    : options_(options), sink_(sink) {
  options_.Check();
  w1_ = VoteUnits(options_.w1);
  w2_ = options_.inverse_cone_enabled ? VoteUnits(options_.w2) : 0;
  w3_ = options_.inverse_cone_enabled ? VoteUnits(options_.w3) : 0;
  threshold_ = VoteUnits(options_.free_vote_threshold);
  cone_stop_squared_m2_ = options_.cone_stop_m * options_.cone_stop_m;
  spread_marks_dirty_ = (w2_ != 0 || w3_ != 0) && (!options_.require_traversal || threshold_ > w1_);
  group_memo_adding_ = options_.require_traversal && w1_ >= threshold_;
}

// CGAL counts finite cells by iterating over all of them; the infinite
// cells (one per convex hull facet) are far fewer.
std::uint64_t Carver::Impl::FiniteCellCount() const {
  if (dt_.dimension() < 3) return dt_.number_of_finite_cells();
  std::size_t infinite = 0;
  dt_.incident_cells(dt_.infinite_vertex(), CGAL::Counting_output_iterator(&infinite));
  return dt_.number_of_cells() - infinite;
}

void Carver::Impl::FillState(CarverStats* s) const {
  s->cells = FiniteCellCount();
  s->vertices = dt_.number_of_vertices();
  s->o_cells = o_cells_;
  s->surface_triangles = boundary_facets_;
  s->live_rays = live_rays_;
  s->pending_points = pending_.size();
  s->vertices_awaiting_removal = removal_queue_.size();
}

CarverStats Carver::Impl::Totals() const {
  CarverStats t = totals_;
  FillState(&t);
  return t;
}

void Carver::Impl::AddCamera(const MapCamera& camera, std::vector<Candidate>* candidates) {
  const Eigen::Vector3d c = camera.world_from_camera.translation();
  if (!Finite(c) || !camera.world_from_camera.matrix().allFinite()) {
    throw InputError("carver camera " + std::to_string(camera.id), "non-finite pose");
  }
  if (camera_slots_.count(camera.id) != 0) {
    throw InputError("carver camera " + std::to_string(camera.id), "camera id sent twice");
  }
  const std::uint32_t slot = TakeSlot(&cameras_, &free_cameras_);
  CameraRecord& rec = cameras_[slot];
  rec = CameraRecord();
  rec.id = camera.id;
  rec.time_ns = camera.time_ns;
  rec.center = Point(c.x(), c.y(), c.z());
  rec.world_from_camera_rotation = camera.world_from_camera.rotation();
  rec.alive = true;
  camera_slots_[camera.id] = slot;
  update_cameras_.push_back(slot);
  newest_camera_ = c;
  newest_camera_id_ = std::max(newest_camera_id_, camera.id);
  have_camera_ = true;

  const double step = options_.steiner_step_m;
  const double radius = options_.steiner_radius_m;
  const auto lo = [&](double v) {
    return static_cast<std::int64_t>(std::floor((v - radius) / step));
  };
  const auto hi = [&](double v) {
    return static_cast<std::int64_t>(std::ceil((v + radius) / step));
  };
  for (std::int64_t ix = lo(c.x()); ix <= hi(c.x()); ++ix) {
    for (std::int64_t iy = lo(c.y()); iy <= hi(c.y()); ++iy) {
      for (std::int64_t iz = lo(c.z()); iz <= hi(c.z()); ++iz) {
        const Eigen::Vector3d g(static_cast<double>(ix) * step, static_cast<double>(iy) * step,
                                static_cast<double>(iz) * step);
        if ((g - c).squaredNorm() > radius * radius) continue;
        const std::uint64_t key = PackGrid(ix, iy, iz);
        if (!steiner_keys_.insert(key).second) continue;
        Candidate cand;
        cand.position = Point(g.x(), g.y(), g.z());
        cand.steiner_key = key;
        candidates->push_back(std::move(cand));
      }
    }
  }
}

void Carver::Impl::AddPoint(const MapPoint& point, std::vector<Candidate>* candidates) {
  ++stats_.points_received;
  const Eigen::Vector3d& p = point.point_in_world;
  if (!Finite(p)) throw InputError("carver point " + std::to_string(point.id), "non-finite");
  if ((point.id & kSteinerBit) != 0) {
    throw InputError("carver point " + std::to_string(point.id), "point id >= 2^63");
  }
  if (point_slots_.count(point.id) != 0) {
    ++stats_.rejected_duplicate;
    return;
  }
  std::vector<CameraId> cams;
  const double max_sq = options_.max_ray_length_m * options_.max_ray_length_m;
  for (CameraId id : point.seen_by) {
    const auto it = camera_slots_.find(id);
    if (it == camera_slots_.end()) continue;
    const Point& c = cameras_[it->second].center;
    const double d2 = (Eigen::Vector3d(c.x(), c.y(), c.z()) - p).squaredNorm();
    if (d2 > max_sq || d2 == 0.0) continue;
    if (std::find(cams.begin(), cams.end(), id) == cams.end()) cams.push_back(id);
  }
  const std::size_t keep = options_.max_rays_per_point;
  if (keep > 0 && cams.size() > keep) {
    // Views spread evenly over the track, its two ends always kept: nearby
    // views of one track carve nearly the same cells.
    std::vector<CameraId> spread;
    spread.reserve(keep);
    const std::size_t n = cams.size();
    for (std::size_t k = 0; k < keep; ++k) {
      const std::size_t at = keep == 1 ? n - 1 : (k * (n - 1) + (keep - 1) / 2) / (keep - 1);
      if (spread.empty() || spread.back() != cams[at]) spread.push_back(cams[at]);
    }
    cams = std::move(spread);
  }
  if (cams.empty()) {
    ++stats_.rejected_no_rays;
    return;
  }
  if (live_points_ >= options_.max_points || dt_.number_of_cells() >= options_.max_cells) {
    ++stats_.rejected_cap;
    return;
  }
  const std::uint32_t slot = TakeSlot(&points_, &free_points_);
  PointRecord& rec = points_[slot];
  rec = PointRecord();
  rec.id = point.id;
  rec.position = Point(p.x(), p.y(), p.z());
  rec.mean_reprojection_error_px = point.mean_reprojection_error_px;
  rec.cameras = std::move(cams);
  rec.state = PointState::kPending;
  point_slots_[point.id] = slot;
  ++live_points_;
  Candidate cand;
  cand.position = rec.position;
  cand.point_slot = slot;
  candidates->push_back(std::move(cand));
}

void Carver::Impl::FreePoint(std::uint32_t slot) {
  PointRecord& rec = points_[slot];
  for (CameraId id : rec.released) {
    const auto it = released_cameras_.find(id);
    if (it != released_cameras_.end() && --it->second.points == 0) released_cameras_.erase(it);
  }
  point_slots_.erase(rec.id);
  rec = PointRecord();
  free_points_.push_back(slot);
  --live_points_;
}

void Carver::Impl::RejectPoint(std::uint32_t slot) { FreePoint(slot); }

void Carver::Impl::AssignIdsAround(Vertex v, std::uint8_t extra_flags) {
  std::vector<Cell>& cells = scratch_.new_cells;
  carving_internal::IncidentCells(dt_, v, &cells);
  for (const Cell& c : cells) {
    if (c->info().id != 0) continue;
    c->info().id = next_cell_id_++;
    c->info().flags |= extra_flags;
    if (dt_.is_infinite(c)) continue;
    for (int i = 0; i < 4; ++i) {
      if (c->vertex(i)->info().near_retired) c->info().flags |= kLocked;
    }
  }
}

void Carver::Impl::FinishInsertedVertex(Vertex v, const Candidate& cand) {
  if (cand.point_slot == kNoSlot) {
    v->info().kind = VertexKind::kSteiner;
    v->info().key = cand.steiner_key;
    ++stats_.steiner_inserted;
  } else {
    PointRecord& rec = points_[cand.point_slot];
    v->info().kind = VertexKind::kPoint;
    v->info().key = rec.id;
    v->info().slot = cand.point_slot;
    rec.vertex = v;
    rec.state = PointState::kInserted;
    for (CameraId cam : rec.cameras) {
      const auto it = camera_slots_.find(cam);
      if (it != camera_slots_.end()) rec.rays.push_back(NewRay(it->second, cand.point_slot));
    }
    rec.cameras.clear();
    rec.cameras.shrink_to_fit();
    ++stats_.points_inserted;
  }
  BucketAdd(v);
}

// The insertion that takes the triangulation beyond max_cells is undone:
// removing the vertex again restores the Delaunay triangulation of the same
// points, with fresh cells that are not in O and carry no counts (the cells
// it replaced were untraced and shrunk out of O before the insertion, and
// the rays crossing them are walked again through the new ones).
Cell Carver::Impl::UndoInsertion(Vertex v) {
  std::vector<Cell>& fresh = scratch_.undone_cells;
  fresh.clear();
  dt_.remove_and_give_new_cells(v, std::back_inserter(fresh));
  for (const Cell& c : fresh) {
    c->info() = carving_internal::CellInfo();
    c->info().id = next_cell_id_++;
    if (dt_.is_infinite(c)) continue;
    // Undoing one of the first insertions can lower the dimension, and a
    // lower-dimensional cell has dimension + 1 vertices.
    for (int i = 0; i <= dt_.dimension(); ++i) {
      if (c->vertex(i)->info().near_retired) c->info().flags |= kLocked;
    }
  }
  return fresh.empty() ? dt_.infinite_cell() : fresh.front();
}

void Carver::Impl::RefuseForCellCap(const Candidate& cand) {
  if (cand.point_slot != kNoSlot) {
    ++stats_.rejected_cap;
    RejectPoint(cand.point_slot);
  } else {
    ++stats_.steiner_blocked;
    pending_steiner_.push_back(cand);
  }
}

void Carver::Impl::BootstrapInsert(std::vector<Candidate>* candidates) {
  for (Candidate& cand : *candidates) {
    const std::size_t before = dt_.number_of_vertices();
    const Vertex v = dt_.insert(cand.position);
    if (dt_.number_of_vertices() == before) {
      if (cand.point_slot != kNoSlot) {
        ++stats_.rejected_duplicate;
        RejectPoint(cand.point_slot);
      }
      continue;
    }
    if (dt_.number_of_cells() > options_.max_cells) {
      UndoInsertion(v);
      RefuseForCellCap(cand);
      continue;
    }
    FinishInsertedVertex(v, cand);
  }
  if (dt_.dimension() == 3) {
    for (auto c = dt_.all_cells_begin(); c != dt_.all_cells_end(); ++c) {
      if (c->info().id == 0) c->info().id = next_cell_id_++;
    }
  }
  ++epoch_;
  ++count_epoch_;
}

void Carver::Impl::InsertBatch(std::vector<Candidate>* candidates) {
  std::int64_t t = NowNs();
  // Phase A: conflict zones in the unchanged triangulation.
  Cell hint;
  const bool any_shrink = LocateConflictZones(candidates, &hint);
  stats_.insert_ns += NowNs() - t;

  // Phase B: shrink O over E = D plus vertex rings, defer what stays in O.
  t = NowNs();
  if (any_shrink) ShrinkConflictRegions(*candidates);
  const std::vector<Cell> destroyed = DeferCandidatesInO(candidates);
  stats_.shrink_ns += NowNs() - t;

  // Phase C: untrace every ray contributing to a cell about to be destroyed.
  t = NowNs();
  const AffectedRays affected = UntraceAround(destroyed);
  stats_.trace_ns += NowNs() - t;
  ForgetShrunkCells(destroyed);

  // Phase D: insert.
  t = NowNs();
  InvalidateCellCounts(destroyed);
  const std::vector<std::uint32_t> new_rays = InsertCandidates(candidates, hint);
  ++epoch_;
  stats_.insert_ns += NowNs() - t;

  // Phase E: retrace the affected rays, trace the new ones.
  t = NowNs();
  RetraceAround(affected);
  TraceRays(new_rays, &stats_.rays_traced);
  stats_.trace_ns += NowNs() - t;
}

// Locates each candidate (hint: the previous one, returned in *hint) and
// computes its conflict zone D; rejects duplicates, points outside the hull
// and zones touching retired cells that carry emitted surface. Returns
// whether some insertable candidate's D meets O.
bool Carver::Impl::LocateConflictZones(std::vector<Candidate>* candidates, Cell* hint) {
  std::vector<Dt::Facet> facets;
  bool any_shrink = false;
  for (Candidate& cand : *candidates) {
    Dt::Locate_type lt;
    int li = 0;
    int lj = 0;
    const Cell c = *hint != Cell() ? dt_.locate(cand.position, lt, li, lj, *hint)
                                   : dt_.locate(cand.position, lt, li, lj);
    *hint = c;
    const bool is_point = cand.point_slot != kNoSlot;
    if (lt == Dt::VERTEX) {
      if (is_point) {
        ++stats_.rejected_duplicate;
        RejectPoint(cand.point_slot);
      }
      cand.conflict.clear();
      continue;
    }
    if (lt == Dt::OUTSIDE_CONVEX_HULL && is_point) {
      ++stats_.rejected_outside;
      RejectPoint(cand.point_slot);
      continue;
    }
    facets.clear();
    cand.conflict.clear();
    dt_.find_conflicts(cand.position, c, std::back_inserter(facets),
                       std::back_inserter(cand.conflict));
    // Locked non-O cells may be destroyed (their replacements are born
    // locked: near_retired vertices). So may retired cells that carry no
    // emitted surface (not in O, no O neighbour), such as the filler cells
    // left by removing retired vertices along the Steiner tube, which new
    // Steiner points ahead of the vehicle often conflict with.
    bool locked = false;
    for (const Cell& d : cand.conflict) {
      if ((d->info().flags & kRetired) && CarriesEmittedSurface(d)) locked = true;
      if (InO(d)) cand.needs_shrink = true;
    }
    if (locked) {
      if (is_point) {
        ++stats_.rejected_locked;
        RejectPoint(cand.point_slot);
      } else {
        ++stats_.steiner_blocked;
        pending_steiner_.push_back(cand);  // retried until it falls behind
      }
      cand.conflict.clear();
      cand.needs_shrink = false;
      cand.insertable = false;
      continue;
    }
    any_shrink = any_shrink || cand.needs_shrink;
    cand.insertable = true;
  }
  return any_shrink;
}

// One shrink over the union of the regions E of all candidates whose D meets
// O. The topology does not change until the insertions: one star-cache pass.
void Carver::Impl::ShrinkConflictRegions(const std::vector<Candidate>& candidates) {
  const StarPassScope star_pass(*this);
  const std::uint32_t region_stamp = NewStamp();
  std::vector<Cell> region;
  std::vector<Cell> targets;
  for (const Candidate& cand : candidates) {
    if (!cand.insertable || !cand.needs_shrink) continue;
    int rings = options_.shrink_rings;
    if (cand.point_slot != kNoSlot) {
      rings = std::min<int>(options_.max_shrink_rings,
                            rings + static_cast<int>(points_[cand.point_slot].attempts));
    }
    // E = cells sharing a vertex with the (rings - 1)-ring region: the
    // last ring is represented by marking those vertices, not enumerated.
    region.clear();
    VertexRingRegion(cand.conflict, std::max(rings - 1, 0), region_stamp, &region);
    if (rings == 0) continue;
    for (const Cell& c : region) {
      for (int i = 0; i < 4; ++i) c->vertex(i)->info().stamp = region_stamp;
    }
    for (const Cell& d : cand.conflict) {
      if (InO(d)) targets.push_back(d);
    }
  }
  Shrink(region_stamp, targets);
}

// A candidate whose D still meets O after shrinking is deferred (a point is
// retried at later updates with more rings). Returns the cells the remaining
// insertions destroy.
std::vector<Cell> Carver::Impl::DeferCandidatesInO(std::vector<Candidate>* candidates) {
  std::vector<std::uint32_t> next_pending;
  std::vector<Cell> destroyed;
  for (Candidate& cand : *candidates) {
    if (!cand.insertable) continue;
    const bool in_o = std::any_of(cand.conflict.begin(), cand.conflict.end(),
                                  [](const Cell& d) { return InO(d); });
    if (in_o) {
      cand.insertable = false;
      if (cand.point_slot == kNoSlot) {
        pending_steiner_.push_back(cand);
      } else {
        ++points_[cand.point_slot].attempts;
        ++stats_.points_deferred;
        next_pending.push_back(cand.point_slot);
      }
      continue;
    }
    destroyed.insert(destroyed.end(), cand.conflict.begin(), cand.conflict.end());
  }
  pending_ = std::move(next_pending);
  return destroyed;
}

// Cells shrunk out of O but about to be destroyed must not seed growing.
void Carver::Impl::ForgetShrunkCells(const std::vector<Cell>& destroyed) {
  const std::uint32_t doomed = NewStamp();
  for (const Cell& d : destroyed) d->info().stamp = doomed;
  shrunk_.erase(std::remove_if(shrunk_.begin(), shrunk_.end(),
                               [doomed](const Cell& c) { return c->info().stamp == doomed; }),
                shrunk_.end());
}

// Cells of D not yet destroyed stay valid: only D cells and cells created in
// this batch can be in later conflict zones (whose vertices are new or
// vertices of D cells: their counts were invalidated before). Returns the
// inserted points' rays, to be traced.
std::vector<std::uint32_t> Carver::Impl::InsertCandidates(std::vector<Candidate>* candidates,
                                                          Cell hint) {
  std::vector<std::uint32_t> new_rays;
  Cell insert_hint = hint;
  for (Candidate& cand : *candidates) {
    if (!cand.insertable) continue;
    Dt::Locate_type lt;
    int li = 0;
    int lj = 0;
    const Cell c = dt_.locate(cand.position, lt, li, lj, insert_hint);
    if (lt == Dt::VERTEX) {
      if (cand.point_slot != kNoSlot) {
        ++stats_.rejected_duplicate;
        RejectPoint(cand.point_slot);
      }
      continue;
    }
    const Vertex v = dt_.insert(cand.position, lt, c, li, lj);
    if (dt_.number_of_cells() > options_.max_cells) {
      insert_hint = UndoInsertion(v);
      RefuseForCellCap(cand);
      continue;
    }
    AssignIdsAround(v, 0);
    FinishInsertedVertex(v, cand);
    if (cand.point_slot != kNoSlot) {
      const PointRecord& rec = points_[cand.point_slot];
      new_rays.insert(new_rays.end(), rec.rays.begin(), rec.rays.end());
    }
    insert_hint = v->cell();
  }
  return new_rays;
}

CarverStats Carver::Impl::Update(const MapUpdate& update) {
  const std::int64_t start = NowNs();
  stats_ = CarverStats();
  ++update_counter_;
  dirty_.clear();
  shrunk_.clear();
  update_cameras_.clear();

  std::int64_t t = NowNs();
  std::vector<Candidate> candidates;
  for (const MapCamera& camera : update.cameras) AddCamera(camera, &candidates);
  for (Candidate& c : pending_steiner_) {
    c.conflict.clear();
    c.needs_shrink = false;
    c.insertable = false;
    candidates.push_back(std::move(c));
  }
  pending_steiner_.clear();
  for (std::uint32_t slot : pending_) {
    Candidate cand;
    cand.position = points_[slot].position;
    cand.point_slot = slot;
    candidates.push_back(std::move(cand));
    ++stats_.points_retried;
  }
  pending_.clear();
  for (const MapPoint& point : update.points) AddPoint(point, &candidates);
  stats_.insert_ns += NowNs() - t;

  if (dt_.dimension() < 3) {
    t = NowNs();
    BootstrapInsert(&candidates);
    stats_.insert_ns += NowNs() - t;
    t = NowNs();
    if (dt_.dimension() == 3) {
      for (std::uint32_t r = 0; r < rays_.size(); ++r) {
        if (rays_[r].state == RayState::kIdle && TraceRay(r)) ++stats_.rays_traced;
      }
    }
    stats_.trace_ns += NowNs() - t;
  } else if (!candidates.empty()) {
    InsertBatch(&candidates);
  }

  if (options_.moving_removal_enabled && dt_.dimension() == 3) {
    t = NowNs();
    RemoveMovingPoints();
    stats_.moving_ns += NowNs() - t;
  }

  t = NowNs();
  MarkBodyCells();
  if (dt_.dimension() == 3) Grow();
  stats_.grow_ns += NowNs() - t;

  t = NowNs();
  if (options_.retirement_enabled && dt_.dimension() == 3) Retire(false);
  stats_.retire_ns += NowNs() - t;

  stats_.total_ns = NowNs() - start;
  AddCounts(stats_, &totals_);
  CarverStats out = stats_;
  FillState(&out);
  out.cameras_outside_o = dt_.dimension() == 3 ? CountCamerasOutsideO() : 0;
  return out;
}

// A camera in the frozen band next to retired space (its cell locked) is
// about to be deleted and no longer counts.
std::uint64_t Carver::Impl::CountCamerasOutsideO() {
  std::uint64_t n = 0;
  for (CameraRecord& cam : cameras_) {
    if (!cam.alive) continue;
    const Cell c = CameraCell(cam, Cell());
    if (c == Cell() || (!InO(c) && !(c->info().flags & (kLocked | kRetired)))) {
      ++n;
    }
  }
  return n;
}

void Carver::Impl::RetireAll() {
  if (dt_.dimension() < 3) return;
  stats_ = CarverStats();
  Retire(true);
  AddCounts(stats_, &totals_);
}

Carver::Carver(const CarverOptions& options, RetiredSurfaceSink* sink)
    : impl_(std::make_unique<Impl>(options, sink)) {}
Carver::~Carver() = default;
CarverStats Carver::Update(const MapUpdate& update) { return impl_->Update(update); }
void Carver::ExtractLiveMesh(TriangleMesh* mesh) const { impl_->ExtractLiveMesh(mesh); }
MapUpdate Carver::LiveInput(std::uint64_t* without_rays) const {
  return impl_->LiveInput(without_rays);
}
void Carver::ExtractFreeSpaceBoundary(TriangleMesh* mesh) const {
  impl_->ExtractFreeSpaceBoundary(mesh);
}
void Carver::RetireAll() { impl_->RetireAll(); }
std::uint64_t Carver::CountCriticalArtifacts() const { return impl_->CountCriticalArtifacts(); }
std::string Carver::CheckInvariants() const { return impl_->CheckInvariants(); }
const std::vector<RemovedPoint>& Carver::RemovedAsMoving() const {
  return impl_->RemovedAsMoving();
}
const CarverOptions& Carver::Options() const { return impl_->Options(); }
CarverStats Carver::Totals() const { return impl_->Totals(); }

}  // namespace edgecarve
