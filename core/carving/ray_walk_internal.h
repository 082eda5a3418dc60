// Straight walk from a free point (a camera centre) to a vertex through a
// Delaunay triangulation, robust to every degenerate position.
//
// Robustness: all decisions are signs of exact orientation predicates. The
// free start point c is perturbed symbolically, c' = c + e*x + e^2*y + e^3*z
// (simulation of simplicity), so the line c'q never passes through a vertex
// or along an edge, and each cell has exactly one exit facet. Because the
// triangulation vertices are not perturbed, the walk returns the cells a ray
// from a point infinitesimally close to c crosses: for rays that hit no
// edge or vertex this is exactly the set of cells the segment meets.
#pragma once

#include <cstdint>
#include <vector>

#include "core/carving/carver_types_internal.h"

namespace edgecarve::carving_internal {

struct WalkStep {
  Cell cell;
  std::int8_t entry = -1;  // facet index the walk came in through (-1: first cell)
  std::int8_t exit = -1;   // facet index the walk leaves through (-1: last cell)
};

// Sign (-1, 0, 1) of orientation(a, b, d, s') with s' the perturbed s.
int PerturbedOrientation(const Point& a, const Point& b, const Point& d, const Point& s);

// The finite cell containing the perturbed point c', or a null handle when c
// is outside the convex hull. `hint` may be null.
Cell LocatePerturbed(const Dt& dt, const Point& c, Cell hint);

// Walks from `start` (the cell of the perturbed c) to vertex q. Appends the
// traversed cells to *path (cleared first). Returns false when the walk
// leaves the finite triangulation or finds no exit (counted by callers as a
// walk failure; with exact predicates neither should happen). The walk ends
// at the first cell incident to q, so it never exceeds the number of cells.
bool WalkToVertex(const Dt& dt, Cell start, const Point& c, Vertex q, std::vector<WalkStep>* path);

}  // namespace edgecarve::carving_internal
