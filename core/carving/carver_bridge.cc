// Bridged changes: a cell that the single-cell test refuses joins O (or
// leaves it) together with the few extra cells that keep every vertex
// regular.
//
// The common refusal is a point seen by several cameras: each of its rays
// carves the cells around its own direction, so the free cells at the
// point's vertex form separate wedges on its link, and O can hold only one
// of them (two would pinch the surface at the point). The cells between
// two wedges lie between rays that all reached the point, in the space the
// camera saw through on its way along the track: joining them as well
// keeps the surface at the point and frees the view past it.
#include <algorithm>

#include "core/carving/carver_impl_internal.h"

namespace edgecarve {
namespace {

using carving_internal::kInO;
using carving_internal::kLocked;
using carving_internal::kRetired;

constexpr std::uint32_t kNone = carving_internal::AddressIndex::kNotFound;

}  // namespace

// Bridges join only free cells and leave only cells that may leave: O
// never claims space no ray (or vehicle body) showed free. Bridges to a
// camera's own cell may also join cells no ray crossed (any_cell).
bool Carver::Impl::Changeable(Cell c, bool adding, bool any_cell) const {
  if (!adding) return CanLeave(c);
  if (any_cell) return !dt_.is_infinite(c) && !(c->info().flags & (kInO | kLocked | kRetired));
  return CanJoin(c);
}

void Carver::Impl::TrialFlip(Cell c) const {
  const bool into_o = !InO(c);
  c->info().flags ^= kInO;
  for (int i = 0; i < 4; ++i) {
    std::uint32_t& n = c->vertex(i)->info().o_cells;
    n = into_o ? n + 1 : n - 1;
  }
}

// The cells of v's star to change so that the part of v's link on the side
// being grown (O when adding, the rest when removing) becomes one disc: its
// components joined along cheapest paths (adding prefers traversed cells,
// removing untraversed ones: 1 against 3), then every hole but one filled.
// False when that needs more than `budget` cells or a cell that may not
// change.
bool Carver::Impl::BridgeAt(Vertex v, bool adding, bool any_cell, std::size_t budget,
                            std::vector<Cell>* bridge) const {
  bridge->clear();
  BridgeScratch& s = scratch_.bridge;
  {
    const auto [begin, size] = StarOf(v);
    s.star.assign(begin, begin + size);
  }
  const std::size_t n = s.star.size();
  s.index.Reset(n);
  for (std::size_t k = 0; k < n; ++k)
    s.index.FindOrInsert(&*s.star[k], static_cast<std::uint32_t>(k));
  auto index_of = [&](Cell c) { return s.index.Find(&*c); };
  s.adjacent.assign(n * 3, kNone);
  s.in.assign(n, 0);
  for (std::size_t k = 0; k < n; ++k) {
    const Cell& c = s.star[k];
    s.in[k] = InO(c) == adding ? 1 : 0;
    const int iv = c->index(v);
    int slot = 0;
    for (int j = 0; j < 4; ++j) {
      if (j == iv) continue;
      s.adjacent[k * 3 + slot++] = index_of(c->neighbor(j));
    }
  }
  auto add = [&](std::uint32_t k) {
    if (!Changeable(s.star[k], adding, any_cell)) return false;
    s.in[k] = 1;
    bridge->push_back(s.star[k]);
    return bridge->size() <= budget;
  };
  // Components of the O cells: label each, join all into the first.
  s.label.assign(n, kNone);
  std::uint32_t components = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (!s.in[k] || s.label[k] != kNone) continue;
    s.queue.assign(1, static_cast<std::uint32_t>(k));
    s.label[k] = components;
    for (std::size_t q = 0; q < s.queue.size(); ++q) {
      for (int a = 0; a < 3; ++a) {
        const std::uint32_t m = s.adjacent[s.queue[q] * 3 + a];
        if (m == kNone || !s.in[m] || s.label[m] != kNone) continue;
        s.label[m] = components;
        s.queue.push_back(m);
      }
    }
    ++components;
  }
  if (components == 0) return true;
  // Dijkstra over the star from the joined set until another component is
  // reached; the path's cells join; repeat until one component is left.
  for (std::uint32_t left = components; left > 1; --left) {
    s.cost.assign(n, ~std::uint32_t{0});
    s.parent.assign(n, kNone);
    s.heap.clear();
    for (std::size_t k = 0; k < n; ++k) {
      if (s.in[k] && s.label[k] == 0) {
        s.cost[k] = 0;
        s.heap.push_back({0, static_cast<std::uint32_t>(k)});
      }
    }
    std::make_heap(s.heap.begin(), s.heap.end(), std::greater<>());
    std::uint32_t reached = kNone;
    while (!s.heap.empty() && reached == kNone) {
      std::pop_heap(s.heap.begin(), s.heap.end(), std::greater<>());
      const auto [d, k] = s.heap.back();
      s.heap.pop_back();
      if (d != s.cost[k]) continue;
      for (int a = 0; a < 3 && reached == kNone; ++a) {
        const std::uint32_t m = s.adjacent[k * 3 + a];
        if (m == kNone || s.cost[m] != ~std::uint32_t{0}) continue;
        s.parent[m] = k;
        if (s.in[m]) {
          reached = m;
          break;
        }
        if (!Changeable(s.star[m], adding, any_cell)) continue;
        // Adding prefers traversed cells, removing untraversed ones.
        const bool traversed = s.star[m]->info().traversals > 0;
        const std::uint32_t step = traversed == adding ? 1 : 3;
        s.cost[m] = d + step;
        s.heap.push_back({d + step, m});
        std::push_heap(s.heap.begin(), s.heap.end(), std::greater<>());
      }
    }
    if (reached == kNone) return false;
    const std::uint32_t joined = s.label[reached];
    for (std::uint32_t k = s.parent[reached]; k != kNone && !(s.in[k] && s.label[k] == 0);
         k = s.parent[k]) {
      if (!add(k)) return false;
      s.label[k] = 0;
    }
    for (std::size_t k = 0; k < n; ++k) {
      if (s.in[k] && s.label[k] == joined) s.label[k] = 0;
    }
  }
  // Holes: components of the cells outside O. The one kept out is the one
  // holding a cell that may not change (at most one may), else the largest.
  s.label.assign(n, kNone);
  std::vector<std::uint32_t>& sizes = s.sizes;
  sizes.clear();
  std::uint32_t fixed_hole = kNone;
  for (std::size_t k = 0; k < n; ++k) {
    if (s.in[k] || s.label[k] != kNone) continue;
    const auto hole = static_cast<std::uint32_t>(sizes.size());
    s.queue.assign(1, static_cast<std::uint32_t>(k));
    s.label[k] = hole;
    bool fixed = false;
    for (std::size_t q = 0; q < s.queue.size(); ++q) {
      fixed = fixed || !Changeable(s.star[s.queue[q]], adding, any_cell);
      for (int a = 0; a < 3; ++a) {
        const std::uint32_t m = s.adjacent[s.queue[q] * 3 + a];
        if (m == kNone || s.in[m] || s.label[m] != kNone) continue;
        s.label[m] = hole;
        s.queue.push_back(m);
      }
    }
    sizes.push_back(static_cast<std::uint32_t>(s.queue.size()));
    if (fixed) {
      if (fixed_hole != kNone) return false;
      fixed_hole = hole;
    }
  }
  if (sizes.size() <= 1) return true;
  std::uint32_t keep = fixed_hole;
  if (keep == kNone) {
    keep = static_cast<std::uint32_t>(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (!s.in[k] && s.label[k] != keep && !add(static_cast<std::uint32_t>(k))) return false;
  }
  return true;
}

bool Carver::Impl::TryBridgedChange(Cell c, bool adding, std::size_t budget, bool any_cell,
                                    std::vector<Cell>* changed) {
  std::vector<Cell>& added = scratch_.bridge.added;
  std::vector<Vertex>& work = scratch_.bridge.work;
  std::vector<Cell>& bridge = scratch_.bridge.cells;
  added.assign(1, c);
  TrialFlip(c);
  work.clear();
  for (int i = 0; i < 4; ++i) work.push_back(c->vertex(i));
  bool ok = true;
  for (std::size_t w = 0; w < work.size() && ok; ++w) {
    const Vertex v = work[w];
    if (dt_.is_infinite(v) || IsRegular(v)) continue;
    if (!BridgeAt(v, adding, any_cell, budget + 1 - added.size(), &bridge) || bridge.empty()) {
      ok = false;
      break;
    }
    for (const Cell& b : bridge) {
      TrialFlip(b);
      added.push_back(b);
      for (int i = 0; i < 4; ++i) {
        const Vertex u = b->vertex(i);
        if (std::find(work.begin() + static_cast<std::ptrdiff_t>(w), work.end(), u) == work.end()) {
          work.push_back(u);
        }
      }
    }
    // v itself is checked again: a pinch at an edge of its link survives
    // joining the components.
    work.push_back(v);
    if (work.size() > 8 * budget + 8) ok = false;
  }
  for (const Cell& a : added) TrialFlip(a);
  if (!ok) return false;
  for (const Cell& a : added) SetO(a, adding);
  ++stats_.bridged_changes;
  stats_.bridge_cells += added.size() - 1;
  changed->insert(changed->end(), added.begin(), added.end());
  return true;
}

}  // namespace edgecarve
