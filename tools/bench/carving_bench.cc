// Google Benchmark for the carving back-end's hot kernels: the exact ray
// walk and the manifold tests (docs/CARVING.md records the numbers).
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "core/carving/manifold_tests_internal.h"
#include "core/carving/ray_walk_internal.h"

namespace edgecarve::carving_internal {
namespace {

// The triangulations here are built once, so one topology epoch serves every call.
constexpr std::uint64_t kEpoch = 1;

// A street-like triangulation: Steiner grid (10 m) plus dense points on two
// facades and a road, 120 m long.
struct Scene {
  Dt dt;
  std::vector<Vertex> points;
  Scene() {
    for (int x = -60; x <= 180; x += 10) {
      for (int y = -50; y <= 50; y += 10) {
        for (int z = -40; z <= 50; z += 10) dt.insert(Point(x, y, z));
      }
    }
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int k = 0; k < 60000; ++k) {
      const double x = u(rng) * 120.0;
      const double kind = u(rng);
      Point p = kind < 0.35  ? Point(x, -9 + 18 * u(rng), 0.02 * u(rng))
                : kind < 0.7 ? Point(x, -9 + 0.02 * u(rng), 12 * u(rng))
                             : Point(x, 9 + 0.02 * u(rng), 12 * u(rng));
      points.push_back(dt.insert(p));
    }
  }
};

Scene& SharedScene() {
  static Scene scene;
  return scene;
}

void BM_RayWalk(benchmark::State& state) {
  Scene& scene = SharedScene();
  std::mt19937 rng(2);
  std::uniform_int_distribution<std::size_t> pick(0, scene.points.size() - 1);
  std::vector<WalkStep> path;
  std::uint64_t cells = 0;
  for (auto _ : state) {
    const Vertex q = scene.points[pick(rng)];
    const Point c(q->point().x() - 5.0 - 30.0 * (pick(rng) % 100) / 100.0, 0.3, 1.65);
    const Cell start = LocatePerturbed(scene.dt, c, q->cell());
    const bool ok = WalkToVertex(scene.dt, start, c, q, &path);
    benchmark::DoNotOptimize(ok);
    cells += path.size();
  }
  state.counters["cells_per_walk"] =
      benchmark::Counter(static_cast<double>(cells) / static_cast<double>(state.iterations()));
  state.counters["cells_per_s"] =
      benchmark::Counter(static_cast<double>(cells), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RayWalk);

void MarkO(Scene& scene) {
  // O: cells whose vertices are all within the street volume above the road.
  for (auto c = scene.dt.finite_cells_begin(); c != scene.dt.finite_cells_end(); ++c) {
    bool in = true;
    for (int i = 0; i < 4; ++i) {
      const Point& p = c->vertex(i)->point();
      in = in && p.y() > -9.01 && p.y() < 9.01 && p.z() > -0.01 && p.z() < 12.01 && p.x() > 0.0 &&
           p.x() < 120.0;
    }
    c->info().flags = in ? kInO : 0;
  }
  RecountIncidentO(scene.dt);
}

void BM_SingleCellTest(benchmark::State& state) {
  Scene& scene = SharedScene();
  MarkO(scene);
  std::vector<Cell> cells;
  for (auto c = scene.dt.finite_cells_begin(); c != scene.dt.finite_cells_end(); ++c) {
    for (int i = 0; i < 4; ++i) {
      if (((c->neighbor(i)->info().flags ^ c->info().flags) & kInO) != 0) {
        cells.push_back(c);
        break;
      }
    }
  }
  ManifoldScratch scratch;
  std::size_t k = 0;
  for (auto _ : state) {
    const Cell c = cells[k++ % cells.size()];
    benchmark::DoNotOptimize(
        SingleCellTest(scene.dt, c, (c->info().flags & kInO) == 0, kEpoch, &scratch));
  }
}
BENCHMARK(BM_SingleCellTest);

void BM_IsRegularVertex(benchmark::State& state) {
  Scene& scene = SharedScene();
  MarkO(scene);
  ManifoldScratch scratch;
  std::size_t k = 0;
  for (auto _ : state) {
    const Vertex v = scene.points[k++ % scene.points.size()];
    benchmark::DoNotOptimize(IsRegularVertex(scene.dt, v, kEpoch, &scratch));
  }
}
BENCHMARK(BM_IsRegularVertex);

}  // namespace
}  // namespace edgecarve::carving_internal

BENCHMARK_MAIN();
