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

// One straight walk along the perturbed line c'q, a cell at a time, so that
// callers can start or stop anywhere on the path (the local retrace after an
// insertion starts next to the changed cells and stops behind them).
class RayWalker {
 public:
  RayWalker(const Dt& dt, const Point& c, Vertex q) : dt_(dt), c_(c), q_(q), qp_(q->point()) {}

  // Starts in `cell`, entered through facet `entry` (-1: `cell` contains c').
  void Start(Cell cell, int entry);
  Cell cell() const { return cell_; }
  int entry() const { return entry_; }
  // The walk ends in the first cell incident to q.
  bool AtTarget() const { return cell_->has_vertex(q_); }
  // The facet the line leaves the current cell by, -1 when none is found
  // (impossible with exact predicates; callers count it as a failure).
  int Exit();
  // Moves through `exit` (from Exit()); false when the next cell is infinite.
  bool Move(int exit);

  enum class Outcome : std::uint8_t { kWalking, kArrived, kFailed };
  // Records the current cell in *path and moves on: kArrived when it is
  // incident to q (recorded with exit -1), kFailed when no exit exists or
  // the next cell is infinite.
  Outcome Step(std::vector<WalkStep>* path);

 private:
  const Dt& dt_;
  const Point& c_;
  Vertex q_;
  const Point& qp_;
  Cell cell_;
  int entry_ = -1;
  bool fresh_ = true;  // no facet crossed yet: the entry facet's edge sides are unknown
  // Vertices (x0, x1, x2) of the facet just crossed in the previous cell's
  // inward order; the directed edges x0x1, x1x2, x2x0 all have side crossed_side_.
  Vertex crossed_[3];
  int crossed_side_ = 0;
  int exit_side_ = 0;
};

// Walks from `start` (the cell of the perturbed c) to vertex q. Appends the
// traversed cells to *path (cleared first). Returns false when the walk
// leaves the finite triangulation or finds no exit (counted by callers as a
// walk failure; with exact predicates neither should happen). The walk ends
// at the first cell incident to q, so it never exceeds the number of cells.
bool WalkToVertex(const Dt& dt, Cell start, const Point& c, Vertex q, std::vector<WalkStep>* path);

}  // namespace edgecarve::carving_internal
