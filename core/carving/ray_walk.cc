#include <array>

#include "core/carving/ray_walk_internal.h"

namespace edgecarve::carving_internal {
namespace {

using Point2 = K::Point_2;

int SignOf(CGAL::Orientation o) { return o == CGAL::POSITIVE ? 1 : (o == CGAL::NEGATIVE ? -1 : 0); }

// Sign of orientation(c', q, a, b): the side of the directed line c'q
// relative to edge ab (a Plücker product). Moving c to the last position is
// an odd permutation.
int LineSide(const Point& c, const Point& q, const Point& a, const Point& b) {
  return -PerturbedOrientation(q, a, b, c);
}

// True when the perturbed line c'q passes through the interior of triangle
// (a, b, d): the three edge sides agree and none is zero.
bool LineThroughTriangle(const Point& c, const Point& q, const Point& a, const Point& b,
                         const Point& d) {
  const int s1 = LineSide(c, q, a, b);
  if (s1 == 0) return false;
  const int s2 = LineSide(c, q, b, d);
  if (s2 != s1) return false;
  return LineSide(c, q, d, a) == s1;
}

bool ContainsPerturbed(const Dt& dt, Cell cell, const Point& c) {
  if (dt.is_infinite(cell)) return false;
  for (int i = 0; i < 4; ++i) {
    int f[3];
    FacetTowardInside(i, f);
    if (PerturbedOrientation(cell->vertex(f[0])->point(), cell->vertex(f[1])->point(),
                             cell->vertex(f[2])->point(), c) <= 0) {
      return false;
    }
  }
  return true;
}

}  // namespace

int PerturbedOrientation(const Point& a, const Point& b, const Point& d, const Point& s) {
  const int s0 = SignOf(CGAL::orientation(a, b, d, s));
  if (s0 != 0) return s0;
  // orientation is affine in s; its derivatives along x, y, z are the
  // cofactors of s's row, i.e. 2D orientations of the projections of a, b, d.
  const int sx =
      SignOf(CGAL::orientation(Point2(a.y(), a.z()), Point2(b.y(), b.z()), Point2(d.y(), d.z())));
  if (sx != 0) return sx;
  const int sy =
      -SignOf(CGAL::orientation(Point2(a.x(), a.z()), Point2(b.x(), b.z()), Point2(d.x(), d.z())));
  if (sy != 0) return sy;
  return SignOf(
      CGAL::orientation(Point2(a.x(), a.y()), Point2(b.x(), b.y()), Point2(d.x(), d.y())));
}

Cell LocatePerturbed(const Dt& dt, const Point& c, Cell hint) {
  if (dt.dimension() < 3) return Cell();
  Dt::Locate_type lt;
  int li = 0;
  int lj = 0;
  const Cell located = hint != Cell() ? dt.locate(c, lt, li, lj, hint) : dt.locate(c, lt, li, lj);
  switch (lt) {
    case Dt::CELL:
      return located;
    case Dt::FACET: {
      const Cell other = located->neighbor(li);
      if (ContainsPerturbed(dt, located, c)) return located;
      if (ContainsPerturbed(dt, other, c)) return other;
      return Cell();
    }
    case Dt::EDGE: {
      auto circ = dt.incident_cells(located, li, lj);
      const auto done = circ;
      do {
        if (ContainsPerturbed(dt, circ, c)) return circ;
      } while (++circ != done);
      return Cell();
    }
    case Dt::VERTEX: {
      std::vector<Cell> cells;
      dt.incident_cells(located->vertex(li), std::back_inserter(cells));
      for (const Cell& cell : cells) {
        if (ContainsPerturbed(dt, cell, c)) return cell;
      }
      return Cell();
    }
    default:
      return Cell();
  }
}

void RayWalker::Start(Cell cell, int entry) {
  cell_ = cell;
  entry_ = entry;
  fresh_ = true;
}

int RayWalker::Exit() {
  int f[3];
  if (fresh_) {
    // No carried-over edge sides: test every facet but the entry one. In the
    // camera cell q must also lie beyond the facet (c' is inside the cell, so
    // the line crosses two facets and only one faces q).
    for (int i = 0; i < 4; ++i) {
      if (i == entry_) continue;
      FacetTowardInside(i, f);
      const Point& a = cell_->vertex(f[0])->point();
      const Point& b = cell_->vertex(f[1])->point();
      const Point& d = cell_->vertex(f[2])->point();
      if (entry_ < 0 && CGAL::orientation(a, b, d, qp_) != CGAL::NEGATIVE) continue;
      if (LineThroughTriangle(c_, qp_, a, b, d)) {
        exit_side_ = LineSide(c_, qp_, a, b);
        return i;
      }
    }
    return -1;
  }
  // Only the three edges from the apex (the vertex opposite the entry facet)
  // need new predicates; the entry facet's edges are known.
  const Vertex apex = cell_->vertex(entry_);
  int apex_side[4] = {0, 0, 0, 0};
  for (int i = 0; i < 4; ++i) {
    if (i != entry_) apex_side[i] = LineSide(c_, qp_, apex->point(), cell_->vertex(i)->point());
  }
  auto side = [&](int u, int w) {
    if (u == entry_) return apex_side[w];
    if (w == entry_) return -apex_side[u];
    const Vertex vu = cell_->vertex(u);
    const Vertex vw = cell_->vertex(w);
    for (int k = 0; k < 3; ++k) {
      if (crossed_[k] == vu) return crossed_[(k + 1) % 3] == vw ? crossed_side_ : -crossed_side_;
    }
    return 0;  // unreachable for a valid entry facet
  };
  for (int i = 0; i < 4; ++i) {
    if (i == entry_) continue;
    FacetTowardInside(i, f);
    const int s1 = side(f[0], f[1]);
    if (s1 != 0 && side(f[1], f[2]) == s1 && side(f[2], f[0]) == s1) {
      exit_side_ = s1;
      return i;
    }
  }
  return -1;
}

bool RayWalker::Move(int exit) {
  int f[3];
  FacetTowardInside(exit, f);
  for (int k = 0; k < 3; ++k) crossed_[k] = cell_->vertex(f[k]);
  crossed_side_ = exit_side_;
  fresh_ = false;
  const Cell next = cell_->neighbor(exit);
  if (dt_.is_infinite(next)) return false;
  entry_ = next->index(cell_);
  cell_ = next;
  return true;
}

RayWalker::Outcome RayWalker::Step(std::vector<WalkStep>* path) {
  const auto in = static_cast<std::int8_t>(entry_);
  if (AtTarget()) {
    path->push_back({cell_, in, -1});
    return Outcome::kArrived;
  }
  const int exit = Exit();
  if (exit < 0) return Outcome::kFailed;
  path->push_back({cell_, in, static_cast<std::int8_t>(exit)});
  return Move(exit) ? Outcome::kWalking : Outcome::kFailed;
}

bool WalkToVertex(const Dt& dt, Cell start, const Point& c, Vertex q, std::vector<WalkStep>* path) {
  path->clear();
  if (start == Cell() || dt.is_infinite(start)) return false;
  RayWalker walker(dt, c, q);
  walker.Start(start, -1);
  // A bound that no correct walk reaches (each cell is crossed at most once);
  // it only turns a predicate bug into a counted failure instead of a hang.
  const std::size_t bound = dt.number_of_cells() + 1;
  while (path->size() < bound) {
    const RayWalker::Outcome outcome = walker.Step(path);
    if (outcome != RayWalker::Outcome::kWalking) return outcome == RayWalker::Outcome::kArrived;
  }
  return false;
}

}  // namespace edgecarve::carving_internal
