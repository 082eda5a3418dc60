// Throughput of the simulator on one core: rendered frames/s at the default
// 1242x375 with supersampling, lidar scans/s. The rates are per CPU second
// (the program is single-threaded), so a machine shared with other jobs
// still reports the one-core speed.
//   sim_bench --benchmark_min_time=3
#include <benchmark/benchmark.h>

#include <vector>

#include "tools/sim/simulator.h"

namespace {

using edgecarve::sim::SimOptions;
using edgecarve::sim::Simulator;

SimOptions BenchOptions() {
  SimOptions options;
  options.frames = 1000000;  // frames only ever advance
  return options;
}

// Frame preparation (scene streaming, poses) plus rendering and the sensor model.
void BM_RenderFrame(benchmark::State& state) {
  SimOptions options = BenchOptions();
  options.supersampling = static_cast<int>(state.range(0));
  options.motion_blur_samples = static_cast<int>(state.range(1));
  options.lidar = false;
  options.path = edgecarve::sim::PathShape::kJunctionTurns;
  Simulator sim(options);
  int k = 0;
  for (auto _ : state) {
    sim.PrepareFrame(k++);
    benchmark::DoNotOptimize(sim.RenderImage());
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderFrame)
    ->ArgNames({"ss", "blur"})
    ->Args({1, 1})
    ->Args({2, 1})
    ->Args({3, 1})
    ->Args({2, 3})
    ->Unit(benchmark::kMillisecond);

void BM_LidarScan(benchmark::State& state) {
  SimOptions options = BenchOptions();
  options.lidar_azimuth_steps = static_cast<int>(state.range(0));
  options.images = false;
  Simulator sim(options);
  std::vector<edgecarve::sim::LidarPoint> points;
  int k = 0;
  for (auto _ : state) {
    sim.PrepareFrame(k++);
    sim.ScanLidar(&points);
    benchmark::DoNotOptimize(points.data());
  }
  state.counters["scans_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["points"] = static_cast<double>(points.size());
}
BENCHMARK(BM_LidarScan)
    ->ArgName("azimuth_steps")
    ->Arg(1000)
    ->Arg(2000)
    ->Arg(4000)
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
