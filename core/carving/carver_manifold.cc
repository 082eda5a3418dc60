// The outside set O: single-cell test, vertex regularity, growing and
// shrinking (Litvinov & Lhuillier's manifold-preserving operations).
#include <algorithm>
#include <iterator>
#include <queue>

#include "core/carving/carver_impl_internal.h"
#include "core/carving/manifold_tests_internal.h"

namespace edgecarve {
namespace {

using carving_internal::kInO;
using carving_internal::kLocked;
using carving_internal::kRetired;

// Extra cells a bridge may move to bring a camera's or a vehicle body's cell into O.
constexpr std::size_t kVehicleBridgeCells = 64;

struct QueueEntry {
  std::int64_t vote;
  std::uint64_t id;
  Cell cell;
};
// Growing: highest vote first, ties by smaller stable id.
struct GrowOrder {
  bool operator()(const QueueEntry& a, const QueueEntry& b) const {
    return a.vote != b.vote ? a.vote < b.vote : a.id > b.id;
  }
};
// Shrinking: lowest vote first, ties by smaller stable id.
struct ShrinkOrder {
  bool operator()(const QueueEntry& a, const QueueEntry& b) const {
    return a.vote != b.vote ? a.vote > b.vote : a.id > b.id;
  }
};

}  // namespace

bool Carver::Impl::CanJoin(Cell c) const {
  if (dt_.is_infinite(c)) return false;
  const carving_internal::CellInfo& info = c->info();
  if (info.flags & (kInO | kLocked | kRetired)) return false;
  if (info.flags & carving_internal::kBody) return true;
  if (options_.require_traversal && info.traversals == 0) return false;
  return w1_ * info.traversals >= threshold_ || CachedVote(c) >= threshold_;
}

bool Carver::Impl::CanLeave(Cell c) const {
  if (dt_.is_infinite(c)) return false;
  const carving_internal::CellInfo& info = c->info();
  if ((info.flags & kInO) == 0 || (info.flags & (kLocked | kRetired))) return false;
  // The rule for joining, with the body flag: a cell that could join may leave.
  return !options_.require_traversal || info.traversals > 0 ||
         (info.flags & carving_internal::kBody) != 0;
}

bool Carver::Impl::SingleCellTest(Cell c, bool adding) const {
  return carving_internal::SingleCellTest(dt_, c, adding, count_epoch_, &scratch_.manifold);
}

// IsRegularVertex with the star taken from the pass's star cache.
bool Carver::Impl::IsRegular(Vertex v) const {
  return carving_internal::IsRegularVertexWith(
      v, count_epoch_, [&] { return StarOf(v); }, &scratch_.manifold);
}

// A several-at-once step enumerates the star of its vertex and of every
// vertex of the cells it would change, and steps at neighbouring vertices
// check the same vertices again (about half the enumerations of a KITTI
// run repeat one made earlier in the same pass). Nothing in a grow or shrink
// pass changes the topology, so a star enumerated once stays exact for the
// pass.
void Carver::Impl::BeginStarPass() const {
  ++star_pass_;
  star_store_.clear();
  star_pass_active_ = true;
}

std::pair<const Cell*, std::size_t> Carver::Impl::StarOf(Vertex v) const {
  if (!star_pass_active_) {
    carving_internal::IncidentCells(dt_, v, &star_scratch_);
    return {star_scratch_.data(), star_scratch_.size()};
  }
  carving_internal::VertexInfo& info = v->info();
  if (info.star_pass != star_pass_) {
    const std::size_t begin = star_store_.size();
    dt_.incident_cells(v, std::back_inserter(star_store_));
    info.star_pass = star_pass_;
    info.star_begin = static_cast<std::uint32_t>(begin);
    info.star_size = static_cast<std::uint32_t>(star_store_.size() - begin);
  }
  return {star_store_.data() + info.star_begin, info.star_size};
}

// Every vertex whose star an insertion or removal changes is a vertex of a
// cell it destroys (a new cell joins the new vertex, or the removed one's
// neighbours, to a facet of the destroyed region).
void Carver::Impl::InvalidateCellCounts(const std::vector<Cell>& doomed_cells) {
  const std::uint64_t t = ++change_clock_;
  for (const Cell& c : doomed_cells) {
    for (int i = 0; i < 4; ++i) {
      carving_internal::VertexInfo& info = c->vertex(i)->info();
      info.cell_count_epoch = 0;
      info.changed = t;
    }
  }
}

void Carver::Impl::UpdateBoundaryFacet(Cell c, int i) {
  if (dt_.is_infinite(c)) return;
  carving_internal::CellInfo& info = c->info();
  const Cell n = c->neighbor(i);
  const bool on = InO(c) && !InO(n) && !(info.flags & kRetired) && !(n->info().flags & kRetired);
  const auto bit = static_cast<std::uint8_t>(1U << i);
  if (on == ((info.boundary_mask & bit) != 0)) return;
  if (on) {
    if (info.boundary_mask == 0) {
      info.boundary_slot = static_cast<std::uint32_t>(boundary_cells_.size());
      boundary_cells_.push_back(c);
    }
    info.boundary_mask |= bit;
    ++boundary_facets_;
    return;
  }
  info.boundary_mask &= static_cast<std::uint8_t>(~bit);
  --boundary_facets_;
  if (info.boundary_mask != 0) return;
  const Cell moved = boundary_cells_.back();
  boundary_cells_[info.boundary_slot] = moved;
  moved->info().boundary_slot = info.boundary_slot;
  boundary_cells_.pop_back();
  info.boundary_slot = carving_internal::kNoSlot;
}

void Carver::Impl::SetO(Cell c, bool in_o) {
  if (in_o) {
    c->info().flags |= kInO;
    ++o_cells_;
    ++stats_.cells_added_to_o;
    for (int i = 0; i < 4; ++i) ++c->vertex(i)->info().o_cells;
  } else {
    c->info().flags &= static_cast<std::uint8_t>(~kInO);
    --o_cells_;
    ++stats_.cells_removed_from_o;
    shrunk_.push_back(c);
    for (int i = 0; i < 4; ++i) --c->vertex(i)->info().o_cells;
  }
  for (int i = 0; i < 4; ++i) {
    const std::uint8_t slot = c->info().star_slot[i];
    if (slot != carving_internal::kNoStarSlot) {
      c->vertex(i)->info().o_mask[slot >> 6] ^= std::uint64_t{1} << (slot & 63);
    }
  }
  for (int i = 0; i < 4; ++i) {
    UpdateBoundaryFacet(c, i);
    const Cell n = c->neighbor(i);
    UpdateBoundaryFacet(n, n->index(c));
  }
}

// What a several-at-once step at v reads: v's star (topology, O flags, and
// which cells may change: flags and traversals, the vote only when adding
// without GroupMemoUsable), and the stars of the vertices of the cells it
// would change (their regularity). A step that changed nothing leaves a
// memo: while v's star and the star of the vertex that refused it are
// unchanged, the step refuses again (the other vertices it checked do not
// matter: one irregular vertex suffices).
bool Carver::Impl::GroupMemoValid(Vertex v, bool adding, bool* attempted) const {
  const carving_internal::VertexInfo& info = v->info();
  const std::uint64_t t = info.group_memo_time;
  if (t == 0 || info.changed > t) return false;
  if (((info.group_memo & carving_internal::kGroupMemoAdding) != 0) != adding) return false;
  if (!GroupMemoUsable(adding)) return false;
  if (info.o_mask[0] != info.group_memo_mask[0] || info.o_mask[1] != info.group_memo_mask[1]) {
    return false;
  }
  // The blocker is alive: removing it would have destroyed a cell of v's
  // star (the cells it shared with v), which stamps v.
  const carving_internal::VertexInfo* blocker = info.group_memo_blocker;
  if (blocker != nullptr &&
      (blocker->changed > t || blocker->o_mask[0] != info.group_memo_blocker_mask[0] ||
       blocker->o_mask[1] != info.group_memo_blocker_mask[1])) {
    return false;
  }
  *attempted = (info.group_memo & carving_internal::kGroupMemoAttempted) != 0;
  return true;
}

bool Carver::Impl::NumberStar(Vertex v, const std::vector<Cell>& star) {
  carving_internal::VertexInfo& info = v->info();
  if (info.StarNumbered()) return true;
  if (star.size() > carving_internal::kMaxNumberedStar) return false;
  info.o_mask[0] = 0;
  info.o_mask[1] = 0;
  for (std::size_t k = 0; k < star.size(); ++k) {
    const Cell& c = star[k];
    c->info().star_slot[c->index(v)] = static_cast<std::uint8_t>(k);
    if (InO(c)) info.o_mask[k >> 6] |= std::uint64_t{1} << (k & 63);
  }
  info.numbered = change_clock_;
  return true;
}

bool Carver::Impl::EvaluateGroupChange(Vertex v, bool adding, std::vector<Cell>* star,
                                       std::vector<Cell>* group, Vertex* blocker) const {
  std::vector<Cell>& cells = *star;
  {
    const auto [begin, size] = StarOf(v);
    cells.assign(begin, begin + size);
  }
  v->info().cell_count = static_cast<std::uint32_t>(cells.size());  // for IsRegular later
  v->info().cell_count_epoch = count_epoch_;
  *blocker = Vertex();
  group->clear();
  for (const Cell& c : cells) {
    if (adding ? CanJoin(c) : CanLeave(c)) group->push_back(c);
  }
  if (group->empty()) return false;
  // Trial flip, o_cells included (the regularity test reads it).
  for (const Cell& c : *group) TrialFlip(c);
  // v first (its star is at hand): it is in every changed cell, so it is
  // the likeliest to fail.
  bool ok = carving_internal::IsRegularStar(v, cells, &scratch_.manifold);
  if (ok) {
    std::vector<Vertex>& to_check = scratch_.group_vertices;
    to_check.clear();
    for (const Cell& c : *group) {
      for (int i = 0; i < 4; ++i) {
        const Vertex w = c->vertex(i);
        if (w != v && std::find(to_check.begin(), to_check.end(), w) == to_check.end()) {
          to_check.push_back(w);
        }
      }
    }
    for (const Vertex& w : to_check) {
      if (!IsRegular(w)) {
        ok = false;
        *blocker = w;
        break;
      }
    }
  }
  for (const Cell& c : *group) TrialFlip(c);
  return ok;
}

// Adds (or removes) every changeable cell at v at once, kept only if v and
// every vertex of those cells stay regular.
bool Carver::Impl::TryGroupChange(Vertex v, bool adding, std::vector<Cell>* changed) {
  bool attempted = false;
  if (GroupMemoValid(v, adding, &attempted)) {
    if (attempted) {
      ++stats_.group_attempts;
      ++stats_.group_skipped;
    }
    return false;
  }
  std::vector<Cell>& star = scratch_.group_star;
  std::vector<Cell>& group = scratch_.group_cells;
  Vertex blocker;
  const bool ok = EvaluateGroupChange(v, adding, &star, &group, &blocker);
  if (!group.empty()) ++stats_.group_attempts;
  if (!ok) {
    carving_internal::VertexInfo& info = v->info();
    info.group_memo_time = 0;
    if (!GroupMemoUsable(adding) || !NumberStar(v, star)) return false;
    if (blocker != Vertex()) {
      // NumberStar does not read the star of a vertex already numbered.
      if (!blocker->info().StarNumbered()) {
        const auto [begin, size] = StarOf(blocker);
        star.assign(begin, begin + size);
      }
      if (!NumberStar(blocker, star)) return false;
      info.group_memo_blocker_mask[0] = blocker->info().o_mask[0];
      info.group_memo_blocker_mask[1] = blocker->info().o_mask[1];
    }
    info.group_memo_time = change_clock_;
    info.group_memo_mask[0] = info.o_mask[0];
    info.group_memo_mask[1] = info.o_mask[1];
    info.group_memo_blocker = blocker == Vertex() ? nullptr : &blocker->info();
    info.group_memo =
        static_cast<std::uint8_t>((adding ? carving_internal::kGroupMemoAdding : 0) |
                                  (group.empty() ? 0 : carving_internal::kGroupMemoAttempted));
    return false;
  }
  ++stats_.group_successes;
  for (const Cell& c : group) SetO(c, adding);
  changed->insert(changed->end(), group.begin(), group.end());
  return true;
}

void Carver::Impl::Grow() {
  ++vote_epoch_;
  const StarPassScope star_pass(*this);
  // A cell waits in the queue at most once: copies would pop back to back
  // (same key) and repeat the same test on the same state.
  const std::uint32_t pass = NewStamp();
  std::priority_queue<QueueEntry, std::vector<QueueEntry>, GrowOrder> queue;
  auto push = [&](Cell c) {
    if (c->info().queued == pass || !CanJoin(c)) return;
    c->info().queued = pass;
    queue.push({CachedVote(c), c->info().id, c});
  };
  auto has_o_neighbour = [](Cell c) {
    for (int i = 0; i < 4; ++i) {
      if (InO(c->neighbor(i))) return true;
    }
    return false;
  };
  for (const Cell& c : dirty_) {
    if (has_o_neighbour(c)) push(c);
  }
  for (const Cell& c : shrunk_) {
    if (dt_.is_infinite(c)) continue;
    push(c);
    for (int i = 0; i < 4; ++i) {
      if (has_o_neighbour(c->neighbor(i))) push(c->neighbor(i));
    }
  }
  // Seeds for new components: the cells of this update's cameras.
  for (std::uint32_t slot : update_cameras_) {
    CameraRecord& cam = cameras_[slot];
    if (!cam.alive) continue;
    const Cell c = CameraCell(cam, Cell());
    if (c != Cell()) push(c);
  }
  std::vector<Cell> failed;
  std::vector<Cell> joined;
  auto run = [&]() {
    while (!queue.empty()) {
      const Cell c = queue.top().cell;
      queue.pop();
      c->info().queued = 0;
      if (!CanJoin(c)) continue;
      if (SingleCellTest(c, true)) {
        SetO(c, true);
        for (int i = 0; i < 4; ++i) push(c->neighbor(i));
      } else if (options_.bridge_max_cells > 0 &&
                 TryBridgedChange(c, true, options_.bridge_max_cells, false, &joined)) {
        for (const Cell& j : joined) {
          for (int i = 0; i < 4; ++i) push(j->neighbor(i));
        }
        joined.clear();
      } else {
        failed.push_back(c);
      }
    }
  };
  run();
  // Several at once around the vertices of cells the single test refused.
  std::vector<Vertex> vertices;
  for (const Cell& c : failed) {
    if (!CanJoin(c)) continue;
    for (int i = 0; i < 4; ++i) vertices.push_back(c->vertex(i));
  }
  auto key_less = [](const Vertex& a, const Vertex& b) {
    return a->info().kind != b->info().kind ? a->info().kind < b->info().kind
                                            : a->info().key < b->info().key;
  };
  std::sort(vertices.begin(), vertices.end(), key_less);
  vertices.erase(std::unique(vertices.begin(), vertices.end()), vertices.end());
  std::vector<Cell> changed;
  for (const Vertex& v : vertices) {
    if (dt_.is_infinite(v)) continue;
    TryGroupChange(v, true, &changed);
  }
  failed.clear();
  for (const Cell& c : changed) {
    for (int i = 0; i < 4; ++i) push(c->neighbor(i));
  }
  run();
  // A camera whose cell is still outside O would see nothing but surface,
  // and a body cell outside O is a wall where the vehicle was: such cells
  // get a bridge of up to kVehicleBridgeCells cells, which may cross cells
  // no ray crossed (they are next to the vehicle).
  if (options_.bridge_max_cells == 0) return;
  bool any = false;
  for (CameraRecord& cam : cameras_) {
    if (!cam.alive) continue;
    const Cell c = CameraCell(cam, Cell());
    if (c == Cell() || !CanJoin(c)) continue;
    if (TryBridgedChange(c, true, kVehicleBridgeCells, true, &joined)) any = true;
  }
  for (const Cell& c : body_outside_o_) {
    if (!CanJoin(c)) continue;
    if (TryBridgedChange(c, true, kVehicleBridgeCells, true, &joined)) any = true;
  }
  if (!any) return;
  for (const Cell& j : joined) {
    for (int i = 0; i < 4; ++i) push(j->neighbor(i));
  }
  joined.clear();
  run();
}

void Carver::Impl::VertexRingRegion(const std::vector<Cell>& seed, int rings, std::uint32_t stamp,
                                    std::vector<Cell>* region) {
  std::vector<Cell> frontier = seed;
  for (const Cell& c : seed) {
    if (c->info().stamp == stamp) continue;
    c->info().stamp = stamp;
    region->push_back(c);
  }
  std::vector<Cell> next;
  const std::uint32_t expanded = NewStamp();
  for (int r = 0; r < rings && !frontier.empty(); ++r) {
    next.clear();
    for (const Cell& f : frontier) {
      for (int i = 0; i < 4; ++i) {
        const Vertex v = f->vertex(i);
        if (dt_.is_infinite(v) || v->info().visit == expanded) continue;
        v->info().visit = expanded;
        const auto [star, size] = StarOf(v);
        for (std::size_t k = 0; k < size; ++k) {
          const Cell& c = star[k];
          if (c->info().stamp == stamp) continue;
          c->info().stamp = stamp;
          region->push_back(c);
          next.push_back(c);
        }
      }
    }
    frontier.swap(next);
  }
}

// Removes cells of the region E (cells whose stamp is `in_region` or with a
// vertex whose stamp is `in_region`) from O with
// manifold-preserving steps until no cell of `targets` is in O or nothing
// more can be removed. Peels outward from the targets, so cells far from
// them stay in O when the targets come free early.
void Carver::Impl::Shrink(std::uint32_t in_region, const std::vector<Cell>& targets) {
  ++vote_epoch_;
  const std::uint32_t target_mark = NewStamp();
  std::int64_t remaining = 0;
  for (const Cell& t : targets) {
    if (t->info().stamp2 == target_mark) continue;
    t->info().stamp2 = target_mark;
    if (InO(t)) ++remaining;
  }
  if (remaining == 0) return;
  std::priority_queue<QueueEntry, std::vector<QueueEntry>, ShrinkOrder> queue;
  const std::uint32_t pass = NewStamp();  // queued marks (see Grow)
  std::uint32_t expanded_pass = NewStamp();
  auto in_e = [&](Cell c) {
    if (c->info().stamp == in_region) return true;
    for (int i = 0; i < 4; ++i) {
      if (c->vertex(i)->info().stamp == in_region) return true;
    }
    return false;
  };
  auto push = [&](Cell c) {
    if (c->info().queued == pass || !CanLeave(c) || !in_e(c)) return;
    c->info().queued = pass;
    queue.push({CachedVote(c), c->info().id, c});
  };
  std::vector<Cell> left;
  auto remove = [&](Cell c) {
    SetO(c, false);
    if (c->info().stamp2 == target_mark) --remaining;
  };
  auto run = [&]() {
    while (!queue.empty() && remaining > 0) {
      const Cell c = queue.top().cell;
      queue.pop();
      c->info().queued = 0;
      if (!CanLeave(c)) continue;
      if (SingleCellTest(c, false)) {
        remove(c);
        for (int i = 0; i < 4; ++i) push(c->neighbor(i));
      } else if (options_.bridge_max_cells > 0 &&
                 TryBridgedChange(c, false, options_.bridge_max_cells, false, &left)) {
        for (const Cell& l : left) {
          if (l->info().stamp2 == target_mark) --remaining;
          for (int i = 0; i < 4; ++i) push(l->neighbor(i));
        }
        left.clear();
      } else if (c->info().expanded != expanded_pass) {
        c->info().expanded = expanded_pass;
        for (int i = 0; i < 4; ++i) push(c->neighbor(i));
      }
    }
  };
  for (const Cell& t : targets) push(t);
  run();
  if (remaining == 0) return;
  std::vector<Vertex> vertices;
  for (const Cell& c : targets) {
    if (!InO(c)) continue;
    for (int i = 0; i < 4; ++i) vertices.push_back(c->vertex(i));
  }
  std::sort(vertices.begin(), vertices.end(), [](const Vertex& a, const Vertex& b) {
    return a->info().kind != b->info().kind ? a->info().kind < b->info().kind
                                            : a->info().key < b->info().key;
  });
  vertices.erase(std::unique(vertices.begin(), vertices.end()), vertices.end());
  std::vector<Cell> changed;
  for (const Vertex& v : vertices) {
    if (dt_.is_infinite(v)) continue;
    const std::size_t before = changed.size();
    if (TryGroupChange(v, false, &changed)) {
      for (std::size_t k = before; k < changed.size(); ++k) {
        if (changed[k]->info().stamp2 == target_mark) --remaining;
      }
    }
    if (remaining == 0) return;
  }
  expanded_pass = NewStamp();
  for (const Cell& c : changed) {
    for (int i = 0; i < 4; ++i) push(c->neighbor(i));
  }
  for (const Cell& t : targets) push(t);
  run();
}

}  // namespace edgecarve
