// Front-end benchmark on a KITTI raw drive: decodes every frame first (PNG
// decoding is not front-end time), then feeds frames and poses to
// EdgePointFrontend and reports per-stage milliseconds per frame and counts.
//
//   edgecarve-frontend-bench --drive DIR [--detector edge|harris|fast] [--step N]
//       [--repeat N] [--threads N] [--cv-threads N] [--budget-ms X]
//       [--klt-window N] [--klt-levels N] [--fb] [--precision]
#include <opencv2/core/utility.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <exception>
#include <string>
#include <vector>

#include "core/common/error.h"
#include "core/frontend/edge_point_frontend.h"
#include "drivers/replay/kitti_raw.h"

namespace {

using edgecarve::DurationNs;
using edgecarve::NanosToMillis;

struct Args {
  std::string drive;
  edgecarve::FrontendOptions options;
  int repeat = 3;
  int cv_threads = -1;  // -1: OpenCV's default
  double budget_ms = 0.0;
};

[[noreturn]] void Usage(const char* why) {
  std::fprintf(stderr,
               "error: %s\nusage: edgecarve-frontend-bench --drive DIR [--detector "
               "edge|harris|fast] [--step N] [--repeat N] [--threads N] [--cv-threads N] "
               "[--budget-ms X] [--klt-window N] [--klt-levels N] [--fb] [--precision]\n",
               why);
  std::exit(2);
}

Args Parse(int argc, char** argv) {
  Args args;
  for (int i = 1; i < argc; ++i) {
    const std::string key = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) Usage(("missing value for " + key).c_str());
      return argv[++i];
    };
    if (key == "--drive") {
      args.drive = value();
    } else if (key == "--detector") {
      const std::string v = value();
      if (v == "edge") {
        args.options.detector = edgecarve::DetectorKind::kEdgePoints;
      } else if (v == "harris") {
        args.options.detector = edgecarve::DetectorKind::kHarris;
      } else if (v == "fast") {
        args.options.detector = edgecarve::DetectorKind::kFast;
      } else {
        Usage("unknown detector");
      }
    } else if (key == "--step") {
      args.options.edge_points.chain_step_px = std::stoi(value());
    } else if (key == "--repeat") {
      args.repeat = std::stoi(value());
    } else if (key == "--threads") {
      args.options.num_threads = std::stoi(value());
    } else if (key == "--cv-threads") {
      args.cv_threads = std::stoi(value());
    } else if (key == "--budget-ms") {
      args.budget_ms = std::stod(value());
    } else if (key == "--klt-window") {
      args.options.klt.window_px = std::stoi(value());
    } else if (key == "--klt-levels") {
      args.options.klt.max_level = std::stoi(value());
    } else if (key == "--fb") {
      args.options.klt.forward_backward_check = true;
    } else if (key == "--precision") {
      // The profile the synthetic ground-truth test uses (exact poses).
      args.options.klt.forward_backward_check = true;
      args.options.estimation.max_position_sigma_m = 0.1;
      args.options.filters.min_edge_epipolar_angle_deg = 15.0;
    } else {
      Usage(("unknown argument " + key).c_str());
    }
  }
  if (args.drive.empty()) Usage("--drive is required");
  if (args.repeat < 1) Usage("--repeat must be >= 1");
  if (const std::string reason = args.options.Check(); !reason.empty()) Usage(reason.c_str());
  return args;
}

double ProcessCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

int Run(const Args& args) {
  if (args.cv_threads >= 0) cv::setNumThreads(args.cv_threads);
  const auto drive = edgecarve::KittiRawDrive::Open(args.drive);
  std::vector<edgecarve::Frame> frames;
  std::vector<edgecarve::Rigid3d> poses;
  for (std::size_t i = 0; i < drive.NumFrames(); ++i) {
    edgecarve::Frame frame;
    frame.sequence = drive.FileIndex(i);
    frame.time_ns = drive.FrameTime(i);
    frame.image = drive.LoadImage(i);
    frames.push_back(std::move(frame));
    poses.push_back(drive.WorldFromCamera(i));
  }
  const auto budget_ns = static_cast<DurationNs>(args.budget_ms * 1e6);
  std::printf(
      "drive %s: %zu frames %dx%d, detector %s, step %d, klt %d px / %d levels, "
      "threads %d, cv threads %d, budget %.1f ms\n",
      args.drive.c_str(), frames.size(), drive.Intrinsics().width, drive.Intrinsics().height,
      edgecarve::ToString(args.options.detector), args.options.edge_points.chain_step_px,
      args.options.klt.window_px, args.options.klt.max_level, args.options.num_threads,
      cv::getNumThreads(), args.budget_ms);
  std::printf(
      "wall ms per frame by stage, then the whole call; cpu = process CPU time (all "
      "threads) per frame\n");
  std::printf("%-4s %8s %8s %8s %8s %8s %8s %8s %8s %8s %8s\n", "run", "pyr", "klt", "filter",
              "extract", "estim", "mean", "median", "p90", "max", "cpu");
  std::vector<double> run_means;
  for (int r = 0; r < args.repeat; ++r) {
    edgecarve::EdgePointFrontend frontend(args.options, drive.Intrinsics());
    std::vector<double> totals;
    std::size_t points = 0;
    double reprojection = 0.0;
    auto take = [&](const edgecarve::MapUpdate& update) {
      for (const auto& p : update.points) reprojection += p.mean_reprojection_error_px;
      points += update.points.size();
    };
    const double cpu_start = ProcessCpuMs();
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const auto result = frontend.ProcessFrame(frames[i], poses[i], budget_ns);
      totals.push_back(NanosToMillis(result.timings.total_ns));
      if (result.update) take(*result.update);
    }
    take(frontend.Finish());
    const double cpu_ms = ProcessCpuMs() - cpu_start;
    const auto& t = frontend.TotalTimings();
    const double n = static_cast<double>(frames.size());
    std::vector<double> sorted = totals;
    std::sort(sorted.begin(), sorted.end());
    const double mean = NanosToMillis(t.total_ns) / n;
    run_means.push_back(mean);
    std::printf("%-4d %8.2f %8.2f %8.2f %8.2f %8.2f %8.2f %8.2f %8.2f %8.2f %8.2f\n", r,
                NanosToMillis(t.pyramid_ns) / n, NanosToMillis(t.tracking_ns) / n,
                NanosToMillis(t.filtering_ns) / n, NanosToMillis(t.extraction_ns) / n,
                NanosToMillis(t.estimation_ns) / n, mean, Median(totals),
                sorted[static_cast<std::size_t>(0.9 * (sorted.size() - 1))], sorted.back(),
                cpu_ms / n);
    if (r == args.repeat - 1) {
      const auto& s = frontend.Totals();
      const double k = std::max(1, s.keyframes);
      std::printf(
          "per keyframe (%d keyframes): extracted %.0f, new tracks %.0f, estimated %.0f, "
          "accepted %.0f\n",
          s.keyframes, s.extracted / k, s.new_tracks / k, s.estimated / k, s.accepted / k);
      std::printf(
          "totals: tracked %d, lost %d, fb %d, epipolar %d, small motion %d, max length %d, "
          "short %d, near track %d, edge along epipolar %d\n",
          s.tracked, s.lost_klt, s.rejected_forward_backward, s.rejected_epipolar,
          s.ended_small_motion, s.ended_max_length, s.discarded_short, s.rejected_near_track,
          s.rejected_edge_along_epipolar);
      std::printf(
          "rejected at estimation: degenerate %d, non-finite %d, angle %d, behind %d, "
          "far %d, reprojection %d, uncertain %d\n",
          s.rejected_degenerate, s.rejected_non_finite, s.rejected_small_angle,
          s.rejected_behind_camera, s.rejected_too_far, s.rejected_reprojection,
          s.rejected_uncertain);
      std::printf("budget cuts: tracks %d, new points %d (cap %d), skipped extractions %d\n",
                  s.cut_tracks_budget, s.cut_new_points_budget, s.cut_new_points_cap,
                  s.extraction_skipped_budget);
      std::printf("points %zu, mean reprojection %.3f px, mean active tracks %.0f\n", points,
                  points > 0 ? reprojection / static_cast<double>(points) : 0.0,
                  static_cast<double>(s.tracks_out) / n);
    }
  }
  std::printf("mean ms/frame over runs: best %.2f, median %.2f\n",
              *std::min_element(run_means.begin(), run_means.end()), Median(run_means));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const Args args = Parse(argc, argv);
  try {
    return Run(args);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
