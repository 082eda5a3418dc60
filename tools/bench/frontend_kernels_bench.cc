// Google Benchmark of the front-end's hot kernel: one pyramidal KLT step
// (OpenCV's calcOpticalFlowPyrLK on prebuilt pyramids), with the front-end's
// default window, levels, iterations and epsilon (core/frontend/
// frontend_options.h). perf puts about 70 % of the front-end's time there
// (docs/FRONTEND.md). The images are a deterministic blurred noise texture,
// KITTI-sized, and the same texture shifted by a sub-pixel motion, so the
// benchmark needs no data set.
//
//   edgecarve-frontend-kernels-bench [--benchmark_min_time=0.5]
#include <benchmark/benchmark.h>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <vector>

#include "core/frontend/frontend_options.h"

namespace {

struct KltScene {
  std::vector<cv::Mat> previous_pyramid;
  std::vector<cv::Mat> pyramid;
  std::vector<cv::Point2f> from;
  std::vector<cv::Point2f> predicted;
};

const KltScene& Scene() {
  static const KltScene scene = [] {
    const edgecarve::KltOptions klt;
    cv::RNG rng(7);
    cv::Mat noise(375, 1242, CV_32F);
    rng.fill(noise, cv::RNG::NORMAL, 128.0, 60.0);
    cv::Mat blurred;
    cv::GaussianBlur(noise, blurred, cv::Size(0, 0), 2.0);
    cv::Mat image;
    blurred.convertTo(image, CV_8U);
    // The next frame: the texture moved by (2.3, -0.7) px.
    const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, 2.3, 0, 1, -0.7);
    cv::Mat next;
    cv::warpAffine(image, next, shift, image.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
    KltScene s;
    const cv::Size window(klt.window_px, klt.window_px);
    cv::buildOpticalFlowPyramid(image, s.previous_pyramid, window, klt.max_level);
    cv::buildOpticalFlowPyramid(next, s.pyramid, window, klt.max_level);
    // About as many tracks as the front-end keeps on KITTI (4,800 active).
    for (int y = 20; y < image.rows - 20; y += 8) {
      for (int x = 20; x < image.cols - 20; x += 8) s.from.emplace_back(x, y);
    }
    s.predicted = s.from;
    return s;
  }();
  return scene;
}

// One tracking call over every track, from the previous position (all
// levels) or from a prediction (the front-end's depth-predicted tracks use
// only the finest predicted_max_level + 1 levels).
void BM_KltStep(benchmark::State& state) {
  const edgecarve::KltOptions klt;
  const bool predicted = state.range(0) != 0;
  const int levels = predicted ? klt.predicted_max_level : klt.max_level;
  const KltScene& scene = Scene();
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
                                  klt.max_iterations, klt.epsilon_px);
  const cv::Size window(klt.window_px, klt.window_px);
  std::vector<cv::Point2f> to;
  std::vector<std::uint8_t> ok;
  std::vector<float> error;
  for (auto _ : state) {
    to = scene.predicted;
    cv::calcOpticalFlowPyrLK(scene.previous_pyramid, scene.pyramid, scene.from, to, ok, error,
                             window, levels, criteria,
                             predicted ? cv::OPTFLOW_USE_INITIAL_FLOW : 0, klt.min_eigen_threshold);
    benchmark::DoNotOptimize(to.data());
  }
  state.counters["tracks"] = static_cast<double>(scene.from.size());
  state.counters["tracks_per_s"] = benchmark::Counter(
      static_cast<double>(scene.from.size()), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_KltStep)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
