#include <gtest/gtest.h>

#include <random>
#include <set>

#include "core/carving/ray_walk_internal.h"

namespace edgecarve::carving_internal {
namespace {

// Closed containment of p in a finite cell (exact).
bool InClosedCell(const Cell& c, const Point& p) {
  for (int i = 0; i < 4; ++i) {
    int f[3];
    FacetTowardInside(i, f);
    if (CGAL::orientation(c->vertex(f[0])->point(), c->vertex(f[1])->point(),
                          c->vertex(f[2])->point(), p) == CGAL::NEGATIVE) {
      return false;
    }
  }
  return true;
}

// Containment up to rounding of the constructed sample point.
bool NearCell(const Cell& c, const Point& p) {
  for (int i = 0; i < 4; ++i) {
    int f[3];
    FacetTowardInside(i, f);
    const Point& a = c->vertex(f[0])->point();
    const Point& b = c->vertex(f[1])->point();
    const Point& d = c->vertex(f[2])->point();
    const auto n = CGAL::cross_product(b - a, d - a);
    if ((p - a) * n < -1e-9) return false;
  }
  return true;
}

// Integer grid plus a few random points: plenty of rays through vertices,
// along edges and inside facets.
Dt DegenerateTriangulation(std::mt19937& rng, std::vector<Vertex>* vertices) {
  Dt dt;
  for (int x = 0; x <= 6; ++x) {
    for (int y = 0; y <= 6; ++y) {
      for (int z = 0; z <= 6; ++z) vertices->push_back(dt.insert(Point(x, y, z)));
    }
  }
  std::uniform_real_distribution<double> u(0.5, 5.5);
  for (int k = 0; k < 40; ++k) vertices->push_back(dt.insert(Point(u(rng), u(rng), u(rng))));
  return dt;
}

TEST(RayWalk, FacetOrderPointsInward) {
  Dt dt;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int k = 0; k < 50; ++k) dt.insert(Point(u(rng), u(rng), u(rng)));
  for (auto c = dt.finite_cells_begin(); c != dt.finite_cells_end(); ++c) {
    for (int i = 0; i < 4; ++i) {
      int f[3];
      FacetTowardInside(i, f);
      EXPECT_EQ(CGAL::orientation(c->vertex(f[0])->point(), c->vertex(f[1])->point(),
                                  c->vertex(f[2])->point(), c->vertex(i)->point()),
                CGAL::POSITIVE);
    }
  }
}

TEST(RayWalk, PerturbedOrientationBreaksTiesConsistently) {
  const Point a(0, 0, 0), b(1, 0, 0), d(0, 1, 0);
  EXPECT_EQ(PerturbedOrientation(a, b, d, Point(0.2, 0.2, 1)), 1);
  EXPECT_EQ(PerturbedOrientation(a, b, d, Point(0.2, 0.2, -1)), -1);
  // On the plane: decided by the symbolic offset, and antisymmetric in the
  // plane orientation.
  const int s = PerturbedOrientation(a, b, d, Point(0.2, 0.2, 0));
  EXPECT_NE(s, 0);
  EXPECT_EQ(PerturbedOrientation(a, d, b, Point(0.2, 0.2, 0)), -s);
}

TEST(RayWalk, WalksThroughDegenerateGridExactly) {
  std::mt19937 rng(7);
  std::vector<Vertex> vertices;
  const Dt dt = DegenerateTriangulation(rng, &vertices);
  ASSERT_TRUE(dt.is_valid());
  std::uniform_int_distribution<int> gi(1, 11);  // inside the hull
  std::uniform_int_distribution<std::size_t> pick(0, vertices.size() - 1);
  std::vector<WalkStep> path;
  int walks = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    // Cameras on half-integer coordinates: on vertices, edges, facets.
    const Point c(gi(rng) * 0.5, gi(rng) * 0.5, gi(rng) * 0.5);
    const Vertex q = vertices[pick(rng)];
    if (q->point() == c) continue;
    const Cell start = LocatePerturbed(dt, c, Cell());
    ASSERT_NE(start, Cell()) << c;
    ASSERT_TRUE(InClosedCell(start, c));
    ASSERT_TRUE(WalkToVertex(dt, start, c, q, &path)) << c << " -> " << q->point();
    ++walks;
    ASSERT_FALSE(path.empty());
    EXPECT_TRUE(path.back().cell->has_vertex(q));
    std::set<std::uint64_t> seen;
    for (std::size_t k = 0; k + 1 < path.size(); ++k) {
      ASSERT_EQ(path[k].cell->neighbor(path[k].exit), path[k + 1].cell);
      ASSERT_EQ(path[k + 1].cell->neighbor(path[k + 1].entry), path[k].cell);
    }
    for (const WalkStep& s : path) {
      EXPECT_TRUE(seen.insert(reinterpret_cast<std::uintptr_t>(&*s.cell)).second)
          << "cell visited twice";
    }
    // Every sample of the segment lies in (the closure of) a traversed cell.
    for (int k = 1; k < 20; ++k) {
      const double t = k / 20.0;
      const Point p(c.x() + t * (q->point().x() - c.x()), c.y() + t * (q->point().y() - c.y()),
                    c.z() + t * (q->point().z() - c.z()));
      bool inside = false;
      for (const WalkStep& s : path) inside = inside || NearCell(s.cell, p);
      EXPECT_TRUE(inside) << "segment sample outside the walked cells";
    }
  }
  EXPECT_GT(walks, 2500);
}

TEST(RayWalk, CameraOutsideHullIsReported) {
  std::mt19937 rng(1);
  std::vector<Vertex> vertices;
  const Dt dt = DegenerateTriangulation(rng, &vertices);
  EXPECT_EQ(LocatePerturbed(dt, Point(-1, 3, 3), Cell()), Cell());
  std::vector<WalkStep> path;
  EXPECT_FALSE(WalkToVertex(dt, Cell(), Point(-1, 3, 3), vertices[10], &path));
}

}  // namespace
}  // namespace edgecarve::carving_internal
