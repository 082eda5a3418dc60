#include <CGAL/iterator.h>

#include <algorithm>

#include "core/carving/manifold_tests_internal.h"

namespace edgecarve::carving_internal {
namespace {
bool InO(Cell c) { return (c->info().flags & kInO) != 0; }
}  // namespace

void IncidentCells(const Dt& dt, Vertex v, std::vector<Cell>* cells) {
  cells->clear();
  dt.incident_cells(v, std::back_inserter(*cells));
}

std::uint32_t IncidentCellCount(const Dt& dt, Vertex v, std::uint64_t topology_epoch,
                                ManifoldScratch* scratch) {
  VertexInfo& info = v->info();
  if (info.cell_count_epoch != topology_epoch) {
    IncidentCells(dt, v, &scratch->cells);
    info.cell_count = static_cast<std::uint32_t>(scratch->cells.size());
    info.cell_count_epoch = topology_epoch;
  }
  return info.cell_count;
}

// Short-circuited single-tetrahedron test: the count F of facet neighbours
// on the other side decides which vertex or edge must be checked.
bool SingleCellTest(const Dt& dt, Cell c, bool adding, std::uint64_t topology_epoch,
                    ManifoldScratch* scratch) {
  auto other = [&](Cell d) { return adding ? InO(d) : !InO(d); };
  int f = 0;
  int fi[4];
  for (int i = 0; i < 4; ++i) {
    if (other(c->neighbor(i))) fi[f++] = i;
  }
  // Touching O is a counter look-up, touching its outside a comparison
  // with the (cached) number of incident cells.
  auto vertex_touches = [&](Vertex v) {
    if (adding) return v->info().o_cells > 0;
    return v->info().o_cells < IncidentCellCount(dt, v, topology_epoch, scratch);
  };
  if (f == 0) {
    for (int i = 0; i < 4; ++i) {
      if (vertex_touches(c->vertex(i))) return false;
    }
    return true;
  }
  if (f == 1) return !vertex_touches(c->vertex(fi[0]));
  if (f == 2) {
    auto circ = dt.incident_cells(c, fi[0], fi[1]);
    const auto done = circ;
    do {
      if (other(circ)) return false;
    } while (++circ != done);
    return true;
  }
  return true;
}

void RecountIncidentO(const Dt& dt) {
  for (auto v = dt.all_vertices_begin(); v != dt.all_vertices_end(); ++v) v->info().o_cells = 0;
  for (auto c = dt.all_cells_begin(); c != dt.all_cells_end(); ++c) {
    if (!InO(c)) continue;
    for (int i = 0; i < 4; ++i) ++c->vertex(i)->info().o_cells;
  }
}

bool IsRegularVertex(const Dt& dt, Vertex v, std::uint64_t topology_epoch,
                     ManifoldScratch* scratch) {
  return IsRegularVertexWith(
      v, topology_epoch,
      [&] {
        IncidentCells(dt, v, &scratch->cells);
        return std::pair<const Cell*, std::size_t>(scratch->cells.data(), scratch->cells.size());
      },
      scratch);
}

bool IsRegularStar(Vertex v, const std::vector<Cell>& cells, ManifoldScratch* scratch) {
  return IsRegularStar(v, cells.data(), cells.size(), scratch);
}

bool IsRegularStar(Vertex v, const Cell* star, std::size_t size, ManifoldScratch* scratch) {
  const Cell* const star_end = star + size;
  bool any_in = false;
  bool any_out = false;
  for (const Cell* c = star; c != star_end; ++c) (InO(*c) ? any_in : any_out) = true;
  if (!any_in || !any_out) return true;
  using LinkVertex = ManifoldScratch::LinkVertex;
  std::vector<LinkVertex>& link = scratch->link;
  AddressIndex& index = scratch->link_index;
  link.clear();
  // The link has fewer vertices than the star has cells (Euler: a closed
  // triangulated sphere has V = F / 2 + 2 <= F for F >= 4).
  index.Reset(size + 2);
  auto add_half = [&](Vertex a, Vertex b) {
    const auto next = static_cast<std::uint32_t>(link.size());
    const std::uint32_t k = index.FindOrInsert(&*a, next);
    if (k == next) {
      link.push_back({a, {b, Vertex()}, 1});
      return true;
    }
    LinkVertex& lv = link[k];
    if (lv.degree >= 2) return false;
    lv.n[lv.degree++] = b;
    return true;
  };
  for (const Cell* it = star; it != star_end; ++it) {
    const Cell& c = *it;
    if (!InO(c)) continue;
    const int iv = c->index(v);
    for (int j = 0; j < 4; ++j) {
      if (j == iv || InO(c->neighbor(j))) continue;
      int a = -1;
      int b = -1;
      for (int k = 0; k < 4; ++k) {
        if (k == iv || k == j) continue;
        (a < 0 ? a : b) = k;
      }
      if (!add_half(c->vertex(a), c->vertex(b)) || !add_half(c->vertex(b), c->vertex(a))) {
        return false;
      }
    }
  }
  for (const LinkVertex& lv : link) {
    if (lv.degree != 2) return false;
  }
  // One cycle through all link vertices.
  Vertex prev;
  Vertex cur = link.front().v;
  std::size_t steps = 0;
  do {
    const LinkVertex* lv = &link[index.Find(&*cur)];
    const Vertex next = (lv->n[0] != prev) ? lv->n[0] : lv->n[1];
    prev = cur;
    cur = next;
    ++steps;
  } while (cur != link.front().v && steps <= link.size());
  return steps == link.size();
}

}  // namespace edgecarve::carving_internal
