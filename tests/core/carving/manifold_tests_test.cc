#include <gtest/gtest.h>

#include <random>
#include <set>

#include "core/carving/manifold_tests_internal.h"

namespace edgecarve::carving_internal {
namespace {

// The triangulations here are built once, so one topology epoch serves every call.
constexpr std::uint64_t kEpoch = 1;

bool InO(Cell c) { return (c->info().flags & kInO) != 0; }

// Full (V, E, F) classification, computed without short cuts.
bool BruteForceSingleCell(const Dt& dt, Cell c, bool adding) {
  auto other = [&](Cell d) { return adding ? InO(d) : !InO(d); };
  int v_count = 0;
  for (int i = 0; i < 4; ++i) {
    std::vector<Cell> cells;
    dt.incident_cells(c->vertex(i), std::back_inserter(cells));
    bool touches = false;
    for (const Cell& d : cells) touches = touches || other(d);
    v_count += touches;
  }
  int e_count = 0;
  for (int i = 0; i < 4; ++i) {
    for (int j = i + 1; j < 4; ++j) {
      auto circ = dt.incident_cells(c, i, j);
      const auto done = circ;
      bool touches = false;
      do {
        touches = touches || other(circ);
      } while (++circ != done);
      e_count += touches;
    }
  }
  int f_count = 0;
  for (int i = 0; i < 4; ++i) f_count += other(c->neighbor(i));
  const std::set<std::array<int, 3>> ok = {{0, 0, 0}, {3, 3, 1}, {4, 5, 2}, {4, 6, 3}, {4, 6, 4}};
  return ok.count({v_count, e_count, f_count}) == 1;
}

TEST(ManifoldTests, ShortCircuitedTestMatchesFullClassification) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 10.0);
  Dt dt;
  for (int k = 0; k < 400; ++k) dt.insert(Point(u(rng), u(rng), u(rng)));
  std::bernoulli_distribution coin(0.5);
  int compared = 0;
  ManifoldScratch scratch;
  for (int round = 0; round < 5; ++round) {
    // Blobby O: cells whose first vertex lies in a random ball.
    const Point centre(u(rng), u(rng), u(rng));
    const double r2 = 4.0 + u(rng) * 3.0;
    for (auto c = dt.finite_cells_begin(); c != dt.finite_cells_end(); ++c) {
      const bool noise = coin(rng) && coin(rng) && coin(rng);
      const bool in = CGAL::squared_distance(c->vertex(0)->point(), centre) < r2 || noise;
      c->info().flags = in ? kInO : 0;
    }
    RecountIncidentO(dt);
    for (auto c = dt.finite_cells_begin(); c != dt.finite_cells_end(); ++c) {
      const bool adding = !InO(c);
      ASSERT_EQ(SingleCellTest(dt, c, adding, kEpoch, &scratch),
                BruteForceSingleCell(dt, c, adding));
      ++compared;
    }
  }
  EXPECT_GT(compared, 5000);
}

TEST(ManifoldTests, RegularityOfSimpleConfigurations) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(0.0, 10.0);
  Dt dt;
  for (int k = 0; k < 200; ++k) dt.insert(Point(u(rng), u(rng), u(rng)));
  const Vertex v = dt.finite_vertices_begin();
  std::vector<Cell> cells;
  dt.incident_cells(v, std::back_inserter(cells));
  for (const Cell& c : cells) c->info().flags = 0;
  RecountIncidentO(dt);
  ManifoldScratch scratch;
  EXPECT_TRUE(IsRegularVertex(dt, v, kEpoch, &scratch));  // no boundary at v
  cells.front()->info().flags = kInO;
  RecountIncidentO(dt);
  if (!dt.is_infinite(cells.front())) {
    EXPECT_TRUE(IsRegularVertex(dt, v, kEpoch, &scratch));  // one tetrahedron: a disc
  }
  // Two cells at v sharing only v: two cycles, not regular.
  for (const Cell& a : cells) {
    for (const Cell& b : cells) {
      if (a == b || dt.is_infinite(a) || dt.is_infinite(b)) continue;
      int shared = 0;
      for (int i = 0; i < 4; ++i) shared += b->has_vertex(a->vertex(i));
      if (shared != 1) continue;
      for (const Cell& c : cells) c->info().flags = 0;
      a->info().flags = kInO;
      b->info().flags = kInO;
      RecountIncidentO(dt);
      EXPECT_FALSE(IsRegularVertex(dt, v, kEpoch, &scratch));
      return;
    }
  }
}

}  // namespace
}  // namespace edgecarve::carving_internal
