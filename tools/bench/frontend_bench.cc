// Front-end benchmark on a KITTI raw drive: decodes every frame first (PNG
// decoding is not front-end time), then feeds frames and poses to
// EdgePointFrontend and reports per-stage milliseconds per frame (wall and
// process CPU time) and counts. On a shared machine report the load too
// (`uptime`): wall times grow with it.
//
// Accuracy of the accepted points of the last run (docs/FRONTEND.md):
// --gt-mesh PLY (a generated drive's exact surface) or --lidar (the drive's
// Velodyne scans, points outside the scanner's vertical field of view are
// not scored): median distance of the points within 20 m of a camera and the
// share of all scored points farther than 0.5 m.
//
//   edgecarve-frontend-bench --drive DIR [--detector edge|harris|fast] [--step N]
//       [--repeat N] [--threads N] [--cv-threads N] [--budget-ms X]
//       [--klt-window N] [--klt-levels N] [--klt-predicted-levels N] [--klt-iterations N]
//       [--no-fb] [--fb-max-px P] [--fb-along-edge F] [--weighted-gn]
//       [--min-track-length N] [--max-track-length N] [--max-reprojection P]
//       [--max-sigma M] [--along-edge F] [--edge-epipolar-deg A] [--canny-high T]
//       [--gt-mesh PLY] [--lidar] [--export-map FILE]
#include <opencv2/core/utility.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/carving/map_export.h"
#include "core/common/error.h"
#include "core/common/options.h"
#include "core/frontend/edge_point_frontend.h"
#include "core/mesh/ply.h"
#include "drivers/replay/kitti_raw.h"
#include "tools/eval/distance.h"
#include "tools/eval/ground_truth.h"

namespace {

using edgecarve::DurationNs;
using edgecarve::NanosToMillis;

struct Args {
  std::string drive;
  edgecarve::FrontendOptions options;
  int repeat = 3;
  int cv_threads = -1;  // -1: OpenCV's default
  double budget_ms = 0.0;
  std::string gt_mesh;     // score against this mesh (PLY)
  bool lidar = false;      // score against the drive's Velodyne scans
  std::string export_map;  // write the last run's back-end input here (core/carving/map_export.h)
};

[[noreturn]] void Usage(const char* why) {
  std::fprintf(stderr,
               "error: %s\nusage: edgecarve-frontend-bench --drive DIR [--detector "
               "edge|harris|fast] [--step N] [--repeat N] [--threads N] [--cv-threads N] "
               "[--budget-ms X] [--klt-window N] [--klt-levels N] [--klt-predicted-levels N] "
               "[--klt-iterations N] [--no-fb] [--fb-max-px P] [--fb-along-edge F] [--weighted-gn] "
               "[--min-track-length N] [--max-track-length N] [--max-reprojection P] "
               "[--max-sigma M] [--along-edge F] [--edge-epipolar-deg A] "
               "[--canny-high T] [--gt-mesh PLY] [--lidar] [--export-map FILE]\n",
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
    } else if (key == "--klt-iterations") {
      args.options.klt.max_iterations = std::stoi(value());
    } else if (key == "--klt-levels") {
      args.options.klt.max_level = std::stoi(value());
      args.options.klt.predicted_max_level =
          std::min(args.options.klt.predicted_max_level, args.options.klt.max_level);
    } else if (key == "--klt-predicted-levels") {
      args.options.klt.predicted_max_level = std::stoi(value());
    } else if (key == "--no-fb") {
      args.options.klt.forward_backward_check = false;
    } else if (key == "--max-sigma") {
      args.options.estimation.max_position_sigma_m = std::stod(value());
    } else if (key == "--fb-max-px") {
      args.options.klt.forward_backward_max_px = std::stod(value());
    } else if (key == "--fb-along-edge") {
      args.options.klt.forward_backward_along_edge_factor = std::stod(value());
    } else if (key == "--weighted-gn") {
      args.options.estimation.weighted_refinement = true;
    } else if (key == "--min-track-length") {
      args.options.filters.min_track_length = std::stoi(value());
    } else if (key == "--max-track-length") {
      args.options.filters.max_track_length = std::stoi(value());
    } else if (key == "--max-reprojection") {
      args.options.estimation.max_mean_reprojection_px = std::stod(value());
    } else if (key == "--canny-high") {
      args.options.edge_points.canny_high = std::stod(value());
    } else if (key == "--edge-epipolar-deg") {
      args.options.filters.min_edge_epipolar_angle_deg = std::stod(value());
    } else if (key == "--along-edge") {
      args.options.estimation.along_edge_sigma_factor = std::stod(value());
    } else if (key == "--gt-mesh") {
      args.gt_mesh = value();
    } else if (key == "--export-map") {
      args.export_map = value();
    } else if (key == "--lidar") {
      args.lidar = true;
    } else {
      Usage(("unknown argument " + key).c_str());
    }
  }
  if (args.drive.empty()) Usage("--drive is required");
  if (args.repeat < 1) Usage("--repeat must be >= 1");
  if (args.lidar && !args.gt_mesh.empty()) Usage("--lidar and --gt-mesh exclude each other");
  if (const std::string reason = edgecarve::CheckMessage(args.options); !reason.empty()) {
    Usage(reason.c_str());
  }
  return args;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Velodyne HDL-64E vertical field of view, degrees (with a margin): points
// outside it have no LiDAR surface to be compared with.
constexpr double kLidarMinElevationDeg = -24.0;
constexpr double kLidarMaxElevationDeg = 1.5;
constexpr double kDegPerRad = 180.0 / 3.14159265358979323846;
constexpr double kNearRangeM = 20.0;
constexpr double kOutlierDistanceM = 0.5;
// Distances are searched up to this far (farther counts as an outlier anyway).
constexpr double kMaxSearchM = 5.0;

struct Scored {
  std::vector<edgecarve::MapPoint> points;
  std::map<edgecarve::CameraId, edgecarve::Rigid3d> world_from_camera;
};

void PrintAccuracy(const Args& args, const edgecarve::KittiRawDrive& drive, const Scored& run) {
  std::vector<Eigen::Vector3d> lidar_points;
  std::optional<edgecarve::eval::PointDistance> lidar;
  std::optional<edgecarve::TriangleMesh> mesh;
  std::optional<edgecarve::eval::TriangleDistance> surface;
  if (args.lidar) {
    edgecarve::eval::GroundTruthOptions options;
    options.max_range_m = 45.0;  // beyond the front-end's 40 m
    options.voxel_m = 0.05;
    lidar_points = edgecarve::eval::VelodyneGroundTruth(drive, {}, options).points;
    lidar.emplace(lidar_points);
  } else {
    mesh = edgecarve::ReadPlyFile(args.gt_mesh);
    surface.emplace(*mesh);
  }
  std::vector<double> near;
  std::size_t scored = 0;
  std::size_t outliers = 0;
  std::size_t outside_fov = 0;
  for (const edgecarve::MapPoint& p : run.points) {
    double range = std::numeric_limits<double>::infinity();
    for (edgecarve::CameraId c : p.seen_by) {
      range =
          std::min(range, (run.world_from_camera.at(c).translation() - p.point_in_world).norm());
    }
    double distance = 0.0;
    if (lidar) {
      const Eigen::Vector3d in_camera =
          run.world_from_camera.at(p.seen_by.front()).inverse() * p.point_in_world;
      const double elevation_deg = std::atan2(-in_camera.y(), in_camera.z()) * kDegPerRad;
      if (elevation_deg < kLidarMinElevationDeg || elevation_deg > kLidarMaxElevationDeg) {
        ++outside_fov;
        continue;
      }
      distance = lidar->Nearest(p.point_in_world, kMaxSearchM).distance;
    } else {
      distance = surface->Nearest(p.point_in_world, kMaxSearchM).distance;
    }
    ++scored;
    if (!(distance <= kOutlierDistanceM)) ++outliers;
    if (range <= kNearRangeM) near.push_back(distance);
  }
  std::printf("accuracy against %s: %zu points scored",
              args.lidar ? "the Velodyne scans" : args.gt_mesh.c_str(), scored);
  if (args.lidar) std::printf(" (%zu outside the LiDAR field of view)", outside_fov);
  std::printf(
      ", median distance within 20 m %.4f m (%zu points), farther than 0.5 m %zu (%.2f %%)\n",
      Median(near), near.size(), outliers,
      scored > 0 ? 100.0 * static_cast<double>(outliers) / static_cast<double>(scored) : 0.0);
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
      "ms per frame by stage and for the whole call: wall, then process CPU time (all threads); "
      "median/p90/max of the wall time per call\n");
  std::printf("%-4s %-5s %8s %8s %8s %8s %8s %8s %8s %8s %8s\n", "run", "clock", "pyr", "klt",
              "filter", "extract", "estim", "total", "median", "p90", "max");
  std::vector<double> run_means;
  std::vector<double> run_cpu_means;
  Scored last_run;
  for (int r = 0; r < args.repeat; ++r) {
    edgecarve::EdgePointFrontend frontend(args.options, drive.Intrinsics());
    std::vector<double> totals;
    std::size_t points = 0;
    double reprojection = 0.0;
    last_run = Scored();
    std::ofstream map_out;
    if (!args.export_map.empty() && r == args.repeat - 1) {
      map_out.open(args.export_map);
      if (!map_out) Usage(("cannot write " + args.export_map).c_str());
      edgecarve::WriteMapInputHeader(map_out);
    }
    auto take = [&](const edgecarve::MapUpdate& update) {
      if (map_out.is_open()) edgecarve::WriteMapUpdate(update, map_out);
      for (const auto& p : update.points) reprojection += p.mean_reprojection_error_px;
      points += update.points.size();
      if (args.lidar || !args.gt_mesh.empty()) {
        for (const auto& c : update.cameras) last_run.world_from_camera[c.id] = c.world_from_camera;
        last_run.points.insert(last_run.points.end(), update.points.begin(), update.points.end());
      }
    };
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const auto result = frontend.ProcessFrame(frames[i], poses[i], budget_ns);
      totals.push_back(NanosToMillis(result.timings.total_ns));
      if (result.update) take(*result.update);
    }
    take(frontend.Finish());
    const auto& t = frontend.TotalTimings();
    const double n = static_cast<double>(frames.size());
    std::vector<double> sorted = totals;
    std::sort(sorted.begin(), sorted.end());
    const double mean = NanosToMillis(t.total_ns) / n;
    const double cpu_mean = NanosToMillis(t.total_cpu_ns) / n;
    run_means.push_back(mean);
    run_cpu_means.push_back(cpu_mean);
    std::printf("%-4d %-5s %8.2f %8.2f %8.2f %8.2f %8.2f %8.2f %8.2f %8.2f %8.2f\n", r, "wall",
                NanosToMillis(t.pyramid_ns) / n, NanosToMillis(t.tracking_ns) / n,
                NanosToMillis(t.filtering_ns) / n, NanosToMillis(t.extraction_ns) / n,
                NanosToMillis(t.estimation_ns) / n, mean, Median(totals),
                sorted[static_cast<std::size_t>(0.9 * (sorted.size() - 1))], sorted.back());
    std::printf("%-4d %-5s %8.2f %8.2f %8.2f %8.2f %8.2f %8.2f\n", r, "cpu",
                NanosToMillis(t.pyramid_cpu_ns) / n, NanosToMillis(t.tracking_cpu_ns) / n,
                NanosToMillis(t.filtering_cpu_ns) / n, NanosToMillis(t.extraction_cpu_ns) / n,
                NanosToMillis(t.estimation_cpu_ns) / n, cpu_mean);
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
  if (args.lidar || !args.gt_mesh.empty()) PrintAccuracy(args, drive, last_run);
  std::printf("mean ms/frame over runs: wall best %.2f, median %.2f; cpu best %.2f, median %.2f\n",
              *std::min_element(run_means.begin(), run_means.end()), Median(run_means),
              *std::min_element(run_cpu_means.begin(), run_cpu_means.end()), Median(run_cpu_means));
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
