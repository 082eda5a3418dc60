// Manifold-preservation tests on the outside set O (cells flagged kInO).
// Internal to core/carving (and its tests and benchmarks).
#pragma once

#include "core/carving/carver_types_internal.h"

namespace edgecarve::carving_internal {

// Litvinov & Lhuillier's single-tetrahedron test, short-circuited by the
// number F of facet neighbours on the other side: F = 0 checks all four
// vertices' incident cells, F = 1 the vertex opposite the shared facet,
// F = 2 the ring of the edge joining the two opposite vertices, F >= 3
// nothing. True when adding (or removing) c keeps the boundary of O a
// 2-manifold. Infinite cells count as outside O. Needs every vertex's
// o_cells count to match the kInO flags.
bool SingleCellTest(const Dt& dt, Cell c, bool adding);

// Sets every vertex's o_cells from the cells' kInO flags (tests, benchmarks
// and the carver's self check; the carver keeps the counts incrementally).
void RecountIncidentO(const Dt& dt);

// True when v's link in the boundary of O is empty or a single cycle.
bool IsRegularVertex(const Dt& dt, Vertex v);

}  // namespace edgecarve::carving_internal
