#include "tools/eval/ground_truth.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <tuple>

#include "core/common/error.h"
#include "core/common/parallel.h"
#include "tools/eval/render.h"
#include "tools/eval/sampling.h"

namespace edgecarve::eval {
namespace {

std::optional<std::size_t> ParseIndex(std::string_view text) {
  std::size_t value = 0;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
  if (result.ec != std::errc() || result.ptr != text.data() + text.size()) return std::nullopt;
  return value;
}

// Kept when in front of the camera, inside its image and within range.
bool InView(const PinholeIntrinsics& intrinsics, const Rigid3d& camera_from_world,
            const Eigen::Vector3d& point_in_world, double max_range_m,
            Eigen::Vector3d* point_in_camera = nullptr) {
  const Eigen::Vector3d p = camera_from_world * point_in_world;
  if (point_in_camera != nullptr) *point_in_camera = p;
  if (p.squaredNorm() > max_range_m * max_range_m) return false;
  const auto pixel = intrinsics.Project(p);
  return pixel && intrinsics.Contains(*pixel);
}

GroundTruth Prepare(const KittiRawDrive& drive, const FrameRange& range,
                    const GroundTruthOptions& options, const char* source) {
  if (const std::string reason = options.Check(); !reason.empty()) {
    throw std::invalid_argument("ground truth options: " + reason);
  }
  GroundTruth gt;
  gt.views = ViewsOf(drive, range);
  gt.intrinsics = drive.Intrinsics();
  gt.origin = drive.Origin();
  gt.frame = "enu";
  gt.source = source;
  gt.max_range_m = options.max_range_m;
  return gt;
}

}  // namespace

std::optional<FrameRange> ParseFrameRange(std::string_view text) {
  FrameRange range;
  const std::size_t colon = text.find(':');
  if (colon == std::string_view::npos) {
    const auto single = ParseIndex(text);
    if (!single) return std::nullopt;
    range.first = *single;
    range.last = *single + 1;
    return range;
  }
  const std::string_view head = text.substr(0, colon);
  const std::string_view tail = text.substr(colon + 1);
  if (!head.empty()) {
    const auto first = ParseIndex(head);
    if (!first) return std::nullopt;
    range.first = *first;
  }
  if (!tail.empty()) {
    const auto last = ParseIndex(tail);
    if (!last) return std::nullopt;
    range.last = *last;
  }
  return range;
}

std::string GroundTruthOptions::Check() const {
  if (!(max_range_m > 0.0)) return "max_range_m must be > 0";
  if (!(voxel_m >= 0.0)) return "voxel_m must be >= 0";
  if (!(gt_mesh_samples_per_m2 > 0.0)) return "gt_mesh_samples_per_m2 must be > 0";
  if (max_gt_mesh_samples == 0) return "max_gt_mesh_samples must be > 0";
  if (!(visibility_tolerance >= 0.0)) return "visibility_tolerance must be >= 0";
  if (num_threads < 1) return "num_threads must be >= 1";
  return "";
}

bool GroundTruth::InAnyView(const Eigen::Vector3d& point_in_world) const {
  for (const CameraView& view : views) {
    if (InView(intrinsics, view.camera_from_world, point_in_world, max_range_m)) {
      return true;
    }
  }
  return false;
}

std::vector<CameraView> ViewsOf(const KittiRawDrive& drive, const FrameRange& range) {
  const std::size_t count = drive.NumFrames();
  const std::size_t last = range.last.value_or(count);
  if (range.first >= last || last > count) {
    throw InputError(drive.DriveDir().string(),
                     "frames " + std::to_string(range.first) + ":" + std::to_string(last) +
                         " are not within the drive's " + std::to_string(count) + " frames");
  }
  std::vector<CameraView> views;
  for (std::size_t i = range.first; i < last; ++i) {
    const Rigid3d world_from_camera = drive.WorldFromCamera(i);
    views.push_back({i, world_from_camera, world_from_camera.inverse()});
  }
  return views;
}

GroundTruth VelodyneGroundTruth(const KittiRawDrive& drive, const FrameRange& range,
                                const GroundTruthOptions& options) {
  GroundTruth gt = Prepare(drive, range, options, "velodyne");
  std::vector<Eigen::Vector3d> kept;
  for (const CameraView& view : gt.views) {
    const VelodyneScan scan = drive.LoadVelodyne(view.frame);
    const Rigid3d world_from_velodyne = drive.WorldFromVelodyne(view.frame);
    const Rigid3d& camera_from_world = view.camera_from_world;
    for (const Eigen::Vector3f& p : scan.points_in_velodyne) {
      const Eigen::Vector3d point_in_world = world_from_velodyne * p.cast<double>();
      if (InView(gt.intrinsics, camera_from_world, point_in_world, options.max_range_m)) {
        kept.push_back(point_in_world);
      }
    }
  }
  gt.raw_points = kept.size();
  gt.points = VoxelDownsample(kept, options.voxel_m);
  return gt;
}

GroundTruth MeshGroundTruth(const KittiRawDrive& drive, const TriangleMesh& gt_mesh,
                            const FrameRange& range, const GroundTruthOptions& options) {
  return MeshGroundTruth(ViewsOf(drive, range), drive.Intrinsics(), drive.Origin(), gt_mesh,
                         options);
}

GroundTruth MeshGroundTruth(const std::vector<CameraView>& views,
                            const PinholeIntrinsics& intrinsics, const GeoOrigin& origin,
                            const TriangleMesh& gt_mesh, const GroundTruthOptions& options) {
  if (const std::string reason = options.Check(); !reason.empty()) {
    throw std::invalid_argument("ground truth options: " + reason);
  }
  GroundTruth gt;
  gt.views = views;
  gt.intrinsics = intrinsics;
  gt.origin = origin;
  gt.frame = "enu";
  gt.source = "gt_mesh";
  gt.max_range_m = options.max_range_m;
  // Only triangles that cover a pixel of some view are sampled: the budget
  // goes to the surface the cameras actually saw.
  std::vector<std::uint8_t> covers_pixel(gt_mesh.triangles.size(), 0);
  for (const CameraView& view : gt.views) {
    const DepthImage depth = RenderDepth(gt_mesh, gt.intrinsics, view.camera_from_world);
    for (std::size_t p = 0; p < depth.triangle.size(); ++p) {
      if (depth.triangle[p] >= 0 && depth.depth[p] <= options.max_range_m) {
        covers_pixel[depth.triangle[p]] = 1;
      }
    }
  }
  std::vector<std::uint32_t> seen_triangles;
  for (std::size_t t = 0; t < covers_pixel.size(); ++t) {
    if (covers_pixel[t] != 0) seen_triangles.push_back(static_cast<std::uint32_t>(t));
  }
  const SurfaceSamples samples =
      SampleSurface(gt_mesh, options.gt_mesh_samples_per_m2, options.max_gt_mesh_samples,
                    options.seed, &seen_triangles);
  std::vector<std::uint8_t> seen(samples.points.size(), 0);
  for (const CameraView& view : gt.views) {
    const Rigid3d& camera_from_world = view.camera_from_world;
    const DepthImage depth = RenderDepth(gt_mesh, gt.intrinsics, camera_from_world);
    ParallelFor(samples.points.size(), options.num_threads, [&](std::size_t k) {
      if (seen[k] != 0) return;
      Eigen::Vector3d p;
      if (InView(gt.intrinsics, camera_from_world, samples.points[k], options.max_range_m, &p) &&
          IsVisible(depth, gt.intrinsics, p, samples.triangles[k], options.visibility_tolerance)) {
        seen[k] = 1;
      }
    });
  }
  std::vector<Eigen::Vector3d> kept;
  for (std::size_t k = 0; k < samples.points.size(); ++k) {
    if (seen[k] != 0) kept.push_back(samples.points[k]);
  }
  gt.raw_points = kept.size();
  gt.points = VoxelDownsample(kept, options.voxel_m);
  return gt;
}

std::vector<Eigen::Vector3d> VoxelDownsample(const std::vector<Eigen::Vector3d>& points,
                                             double voxel_m) {
  if (voxel_m <= 0.0 || points.empty()) return points;
  using Key = std::tuple<std::int64_t, std::int64_t, std::int64_t>;
  std::vector<std::pair<Key, std::uint32_t>> keyed(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d cell = (points[i] / voxel_m).array().floor();
    keyed[i] = {Key(static_cast<std::int64_t>(cell.x()), static_cast<std::int64_t>(cell.y()),
                    static_cast<std::int64_t>(cell.z())),
                static_cast<std::uint32_t>(i)};
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<std::pair<std::uint32_t, std::uint32_t>> chosen;  // (first index, chosen index)
  for (std::size_t i = 0; i < keyed.size();) {
    std::size_t j = i;
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    while (j < keyed.size() && keyed[j].first == keyed[i].first)
      centroid += points[keyed[j++].second];
    centroid /= static_cast<double>(j - i);
    std::uint32_t best = keyed[i].second;
    for (std::size_t k = i; k < j; ++k) {
      if ((points[keyed[k].second] - centroid).squaredNorm() <
          (points[best] - centroid).squaredNorm()) {
        best = keyed[k].second;
      }
    }
    chosen.emplace_back(keyed[i].second, best);  // keyed[i] is the voxel's lowest index
    i = j;
  }
  std::sort(chosen.begin(), chosen.end());
  std::vector<Eigen::Vector3d> out;
  out.reserve(chosen.size());
  for (const auto& entry : chosen) out.push_back(points[entry.second]);
  return out;
}

}  // namespace edgecarve::eval
