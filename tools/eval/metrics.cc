#include "tools/eval/metrics.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>

#include "core/common/parallel.h"
#include "tools/eval/distance.h"
#include "tools/eval/sampling.h"

namespace edgecarve::eval {
namespace {

constexpr double kEarthRadiusM = 6378137.0;

double Quantile(const std::vector<double>& sorted, double q) {
  const double position = q * static_cast<double>(sorted.size() - 1);
  const auto below = static_cast<std::size_t>(std::floor(position));
  const std::size_t above = std::min(below + 1, sorted.size() - 1);
  const double t = position - static_cast<double>(below);
  return sorted[below] + t * (sorted[above] - sorted[below]);
}

std::string BoxText(const Eigen::AlignedBox3d& box) {
  std::ostringstream out;
  out.precision(1);
  out << std::fixed << "[" << box.min().x() << ", " << box.min().y() << ", " << box.min().z()
      << "] .. [" << box.max().x() << ", " << box.max().y() << ", " << box.max().z() << "]";
  return out.str();
}

// Approximate ground distance between two geodetic points, metres; only
// used to tell "same anchor" from "another anchor".
double OriginShiftM(const GeoOrigin& a, const GeoOrigin& b) {
  const double to_rad = std::numbers::pi / 180.0;
  const double north = (a.latitude_deg - b.latitude_deg) * to_rad * kEarthRadiusM;
  const double east = (a.longitude_deg - b.longitude_deg) * to_rad * kEarthRadiusM *
                      std::cos(a.latitude_deg * to_rad);
  const double up = a.altitude_m - b.altitude_m;
  return std::sqrt(north * north + east * east + up * up);
}

}  // namespace

std::string EvalOptions::Check() const {
  if (!(fscore_threshold_m > 0.0)) return "fscore_threshold_m must be > 0";
  if (!(mesh_samples_per_m2 > 0.0)) return "mesh_samples_per_m2 must be > 0";
  if (max_mesh_samples == 0) return "max_mesh_samples must be > 0";
  if (num_threads < 1) return "num_threads must be >= 1";
  if (!(origin_tolerance_m >= 0.0)) return "origin_tolerance_m must be >= 0";
  if (!(min_in_view_fraction >= 0.0 && min_in_view_fraction <= 1.0)) {
    return "min_in_view_fraction must be in [0, 1]";
  }
  return "";
}

ErrorStats ComputeStats(const std::vector<double>& values) {
  ErrorStats stats;
  stats.count = values.size();
  if (values.empty()) return stats;
  std::vector<double> sorted = values;
  std::sort(sorted.begin(), sorted.end());
  double sum = 0.0;
  double sum2 = 0.0;
  for (const double v : sorted) {
    sum += v;
    sum2 += v * v;
  }
  const auto n = static_cast<double>(sorted.size());
  stats.mean = sum / n;
  stats.rmse = std::sqrt(sum2 / n);
  stats.median = Quantile(sorted, 0.5);
  stats.p90 = Quantile(sorted, 0.9);
  stats.max = sorted.back();
  return stats;
}

std::string CheckComparable(const TriangleMesh& mesh, const PlyMetadata& metadata,
                            const GroundTruth& gt, const EvalOptions& options,
                            std::vector<std::string>* notes) {
  if (mesh.triangles.empty()) return "the mesh has no triangles";
  if (gt.points.empty()) {
    return "the ground truth is empty (no " + gt.source +
           " point inside the camera images within range of the frames used)";
  }
  if (metadata.frame.empty()) {
    if (notes != nullptr) {
      notes->push_back("the mesh file has no 'comment edgecarve frame' line; assuming '" +
                       gt.frame + "'");
    }
  } else if (metadata.frame != gt.frame) {
    return "the mesh is in frame convention '" + metadata.frame + "' but the ground truth is in '" +
           gt.frame + "'";
  }
  if (metadata.origin.valid && gt.origin.valid) {
    const double shift = OriginShiftM(metadata.origin, gt.origin);
    if (shift > options.origin_tolerance_m) {
      std::ostringstream out;
      out.precision(1);
      out << std::fixed << "the mesh's geodetic origin is " << shift
          << " m from the drive's (another drive or another anchor)";
      return out.str();
    }
  }
  Eigen::AlignedBox3d mesh_box;
  for (const auto& t : mesh.triangles) {
    for (const std::uint32_t v : t) {
      if (v >= mesh.vertices.size()) return "the mesh has a triangle index out of range";
      mesh_box.extend(mesh.vertices[v]);
    }
  }
  if (!mesh_box.sizes().allFinite()) return "the mesh has non-finite vertices";
  Eigen::AlignedBox3d gt_box;
  for (const Eigen::Vector3d& p : gt.points) gt_box.extend(p);
  const Eigen::Vector3d margin = Eigen::Vector3d::Constant(options.fscore_threshold_m);
  const Eigen::AlignedBox3d grown(gt_box.min() - margin, gt_box.max() + margin);
  if (!grown.intersects(mesh_box)) {
    return "the mesh's bounding box " + BoxText(mesh_box) +
           " does not overlap the ground truth's " + BoxText(gt_box) +
           " (another frame convention or another drive?)";
  }
  return "";
}

SurfaceSamples SampleMeshInView(const TriangleMesh& mesh, const GroundTruth& gt,
                                const EvalOptions& options) {
  // Only what the cameras can reach is sampled, so the sample budget is
  // not spent on parts of a large map far from the frames evaluated.
  std::vector<Eigen::Vector3d> centres;
  for (const CameraView& view : gt.views) centres.push_back(view.world_from_camera.translation());
  const std::vector<std::uint32_t> near = TrianglesNear(mesh, centres, gt.max_range_m);
  const SurfaceSamples samples = SampleSurface(mesh, options.mesh_samples_per_m2,
                                               options.max_mesh_samples, options.seed, &near);
  std::vector<std::uint8_t> in_view(samples.points.size(), 0);
  ParallelFor(samples.points.size(), options.num_threads,
              [&](std::size_t k) { in_view[k] = gt.InAnyView(samples.points[k]) ? 1 : 0; });
  SurfaceSamples view_samples;
  view_samples.area_m2 = samples.area_m2;
  view_samples.area_per_sample_m2 = samples.area_per_sample_m2;
  view_samples.drawn = samples.drawn;
  for (std::size_t k = 0; k < samples.points.size(); ++k) {
    if (in_view[k] == 0) continue;
    view_samples.points.push_back(samples.points[k]);
    view_samples.triangles.push_back(samples.triangles[k]);
  }
  return view_samples;
}

std::string CheckInView(const SurfaceSamples& view_samples, const EvalOptions& options) {
  const std::size_t in_view = view_samples.points.size();
  if (options.min_in_view_fraction <= 0.0) return "";
  if (view_samples.drawn == 0) {
    return "no part of the mesh lies within range of the evaluated cameras (another frame "
           "convention, another drive, or other --frames?)";
  }
  const double fraction = static_cast<double>(in_view) / static_cast<double>(view_samples.drawn);
  if (fraction >= options.min_in_view_fraction) return "";
  char text[320];
  std::snprintf(text, sizeof text,
                "only %zu of the %zu mesh samples near the cameras (%.2f %%) lie inside a camera "
                "image within range, fewer than %.2f %%: the mesh is probably in another frame "
                "(camera coordinates?) or of other frames (--min-in-view 0 evaluates it anyway)",
                in_view, view_samples.drawn, 100.0 * fraction,
                100.0 * options.min_in_view_fraction);
  return text;
}

EvalResult Evaluate(const TriangleMesh& mesh, const GroundTruth& gt, const TriangleMesh* gt_mesh,
                    const EvalOptions& options) {
  return Evaluate(mesh, gt, gt_mesh, SampleMeshInView(mesh, gt, options), nullptr, options);
}

EvalResult Evaluate(const TriangleMesh& mesh, const GroundTruth& gt, const TriangleMesh* gt_mesh,
                    SurfaceSamples view_samples, const std::vector<std::uint8_t>* evidence,
                    const EvalOptions& options) {
  EvalResult result;
  result.threshold_m = options.fscore_threshold_m;
  result.topology = AnalyzeTopology(mesh);

  const TriangleDistance to_mesh(mesh);
  result.gt_errors.assign(gt.points.size(), 0.0);
  ParallelFor(gt.points.size(), options.num_threads,
              [&](std::size_t i) { result.gt_errors[i] = to_mesh.Nearest(gt.points[i]).distance; });
  result.gt_to_mesh = ComputeStats(result.gt_errors);

  result.mesh_area_m2 = SurfaceArea(mesh);
  result.mesh_samples = view_samples.drawn;
  result.mesh_samples_in_view = view_samples.points.size();
  std::vector<Eigen::Vector3d> kept;
  if (evidence != nullptr && evidence->size() == view_samples.points.size()) {
    result.reverse_cropped = true;
    for (std::size_t k = 0; k < view_samples.points.size(); ++k) {
      if ((*evidence)[k] != kNoEvidence) kept.push_back(view_samples.points[k]);
    }
  } else {
    kept = view_samples.points;
  }
  result.view_samples = std::move(view_samples);
  result.mesh_samples_reverse = kept.size();
  std::vector<double> reverse(kept.size(), 0.0);
  if (gt_mesh != nullptr) {
    result.reverse_reference = "gt mesh";
    const TriangleDistance to_gt(*gt_mesh);
    ParallelFor(kept.size(), options.num_threads,
                [&](std::size_t k) { reverse[k] = to_gt.Nearest(kept[k]).distance; });
  } else {
    result.reverse_reference = "velodyne points";
    const PointDistance to_gt(gt.points);
    ParallelFor(kept.size(), options.num_threads,
                [&](std::size_t k) { reverse[k] = to_gt.Nearest(kept[k]).distance; });
  }
  result.mesh_to_gt = ComputeStats(reverse);

  const double tau = options.fscore_threshold_m;
  const auto within = [tau](const std::vector<double>& d) {
    if (d.empty()) return 0.0;
    const auto n = std::count_if(d.begin(), d.end(), [tau](double x) { return x < tau; });
    return static_cast<double>(n) / static_cast<double>(d.size());
  };
  result.recall = within(result.gt_errors);
  result.precision = within(reverse);
  const double sum = result.precision + result.recall;
  result.fscore = sum > 0.0 ? 2.0 * result.precision * result.recall / sum : 0.0;
  return result;
}

TriangleMesh SnappedToTruth(const TriangleMesh& mesh, const GroundTruth& gt, double max_m,
                            std::size_t* moved) {
  TriangleMesh out = mesh;
  *moved = 0;
  if (gt.points.empty()) return out;
  const PointDistance nearest(gt.points);
  for (Eigen::Vector3d& v : out.vertices) {
    const NearestResult hit = nearest.Nearest(v, max_m);
    if (hit.distance > max_m) continue;
    v = gt.points[hit.index];
    ++*moved;
  }
  return out;
}

}  // namespace edgecarve::eval
