// Manifold-preservation tests on the outside set O (cells flagged kInO).
// Internal to core/carving (and its tests and benchmarks).
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

#include "core/carving/address_index_internal.h"
#include "core/carving/carver_types_internal.h"

namespace edgecarve::carving_internal {

// Buffers the tests below reuse from call to call so that they do not
// allocate per call. The caller owns one per thread that runs the tests
// (the carver owns one); what they hold means nothing between calls.
struct ManifoldScratch {
  struct LinkVertex {
    Vertex v;
    Vertex n[2];
    int degree;
  };
  std::vector<Cell> cells;
  std::vector<LinkVertex> link;
  AddressIndex link_index;  // link vertex -> its index in `link`
};

// Litvinov & Lhuillier's single-tetrahedron test, short-circuited by the
// number F of facet neighbours on the other side: F = 0 checks all four
// vertices' incident cells, F = 1 the vertex opposite the shared facet,
// F = 2 the ring of the edge joining the two opposite vertices, F >= 3
// nothing. True when adding (or removing) c keeps the boundary of O a
// 2-manifold. Infinite cells count as outside O. Needs every vertex's
// o_cells count to match the kInO flags. `topology_epoch` (> 0) validates
// the vertices' cached incident-cell counts (IncidentCellCount): it must
// change whenever cells are created or destroyed, unless the caller resets
// cell_count_epoch of every vertex whose star changed (the carver does).
bool SingleCellTest(const Dt& dt, Cell c, bool adding, std::uint64_t topology_epoch,
                    ManifoldScratch* scratch);

// The cells incident to v (infinite ones included) into *cells (cleared
// first, so callers can reuse one buffer): CGAL's incident_cells. Not
// thread-safe (it writes the cells' TDS marks).
void IncidentCells(const Dt& dt, Vertex v, std::vector<Cell>* cells);

// Number of cells incident to v (infinite ones included), enumerated once
// per topology epoch and cached in v's info.
std::uint32_t IncidentCellCount(const Dt& dt, Vertex v, std::uint64_t topology_epoch,
                                ManifoldScratch* scratch);

// Sets every vertex's o_cells from the cells' kInO flags (tests, benchmarks
// and the carver's self check; the carver keeps the counts incrementally).
void RecountIncidentO(const Dt& dt);

// The same from v's incident cells, already enumerated by the caller.
bool IsRegularStar(Vertex v, const std::vector<Cell>& star, ManifoldScratch* scratch);
bool IsRegularStar(Vertex v, const Cell* star, std::size_t size, ManifoldScratch* scratch);

// True when v's link in the boundary of O is empty or a single cycle. Needs
// o_cells and `topology_epoch` as SingleCellTest does. The star is asked
// for only when the counts cannot decide: star() returns (cells, size),
// e.g. from a cache of stars.
template <typename StarFn>
bool IsRegularVertexWith(Vertex v, std::uint64_t topology_epoch, StarFn&& star,
                         ManifoldScratch* scratch) {
  VertexInfo& info = v->info();
  const std::uint32_t in_o = info.o_cells;
  if (in_o == 0) return true;
  if (info.cell_count_epoch == topology_epoch && in_o == info.cell_count) return true;
  // Enumerated once: the star gives the count as well.
  const auto [cells, size] = star();
  info.cell_count = static_cast<std::uint32_t>(size);
  info.cell_count_epoch = topology_epoch;
  if (in_o == info.cell_count) return true;
  return IsRegularStar(v, cells, size, scratch);
}
// With the star enumerated from dt (into scratch->cells).
bool IsRegularVertex(const Dt& dt, Vertex v, std::uint64_t topology_epoch,
                     ManifoldScratch* scratch);

}  // namespace edgecarve::carving_internal
