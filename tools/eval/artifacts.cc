#include "tools/eval/artifacts.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <tuple>

#include "core/common/parallel.h"
#include "tools/eval/distance.h"
#include "tools/eval/render.h"

namespace edgecarve::eval {
namespace {

constexpr double kMinElevationDeg = -30.0;  // below the HDL-64E's lowest beam (-24.8 deg)
constexpr double kMaxElevationDeg = 10.0;   // above its highest (+2 deg)

// Nearest return per (elevation, azimuth) bin of one scan; 0 = no return.
class RangeImage {
 public:
  RangeImage(const VelodyneScan& scan, const ArtifactOptions& options)
      : azimuth_bin_(options.azimuth_bin_deg * std::numbers::pi / 180.0),
        elevation_bin_(options.elevation_bin_deg * std::numbers::pi / 180.0),
        columns_(static_cast<int>(std::ceil(2.0 * std::numbers::pi / azimuth_bin_))),
        rows_(static_cast<int>(
            std::ceil((kMaxElevationDeg - kMinElevationDeg) / options.elevation_bin_deg))),
        range_(static_cast<std::size_t>(columns_) * rows_, 0.0F) {
    for (const Eigen::Vector3f& p : scan.points_in_velodyne) {
      int row = 0;
      int column = 0;
      const double r = p.cast<double>().norm();
      if (!Bin(p.cast<double>(), &row, &column) || r <= 0.0) continue;
      float& cell = range_[static_cast<std::size_t>(row) * columns_ + column];
      if (cell == 0.0F || r < cell) cell = static_cast<float>(r);
    }
  }

  // Smallest return around the direction of p (3 x 3 bins), or 0 when the
  // bin of p itself saw nothing (no evidence either way).
  double NearestAround(const Eigen::Vector3d& p) const {
    int row = 0;
    int column = 0;
    if (!Bin(p, &row, &column) || At(row, column) == 0.0F) return 0.0;
    double nearest = std::numeric_limits<double>::infinity();
    for (int dr = -1; dr <= 1; ++dr) {
      for (int dc = -1; dc <= 1; ++dc) {
        const int r = row + dr;
        if (r < 0 || r >= rows_) continue;
        const float value = At(r, (column + dc + columns_) % columns_);
        if (value > 0.0F) nearest = std::min(nearest, static_cast<double>(value));
      }
    }
    return nearest;
  }

 private:
  bool Bin(const Eigen::Vector3d& p, int* row, int* column) const {
    const double horizontal = std::hypot(p.x(), p.y());
    const double elevation = std::atan2(p.z(), horizontal) * 180.0 / std::numbers::pi;
    if (elevation < kMinElevationDeg || elevation >= kMaxElevationDeg) return false;
    const double azimuth = std::atan2(p.y(), p.x()) + std::numbers::pi;
    *column = std::min(columns_ - 1, static_cast<int>(azimuth / azimuth_bin_));
    *row = std::min(rows_ - 1, static_cast<int>((elevation - kMinElevationDeg) /
                                                (elevation_bin_ * 180.0 / std::numbers::pi)));
    return true;
  }
  float At(int row, int column) const {
    return range_[static_cast<std::size_t>(row) * columns_ + column];
  }

  double azimuth_bin_;
  double elevation_bin_;
  int columns_;
  int rows_;
  std::vector<float> range_;
};

double DistanceToPolyline(const Eigen::Vector3d& p, const std::vector<Eigen::Vector3d>& line) {
  if (line.size() == 1) return (p - line[0]).norm();
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t k = 1; k < line.size(); ++k) {
    const Eigen::Vector3d ab = line[k] - line[k - 1];
    const double length2 = ab.squaredNorm();
    const double t =
        length2 > 0.0 ? std::clamp((p - line[k - 1]).dot(ab) / length2, 0.0, 1.0) : 0.0;
    best = std::min(best, (line[k - 1] + t * ab - p).norm());
  }
  return best;
}

}  // namespace

std::string ArtifactOptions::Check() const {
  if (!(free_space_margin_m >= 0.0)) return "free_space_margin_m must be >= 0";
  if (!(free_space_margin_relative >= 0.0)) return "free_space_margin_relative must be >= 0";
  if (!(min_area_m2 >= 0.0)) return "min_area_m2 must be >= 0";
  if (!(path_radius_m >= 0.0)) return "path_radius_m must be >= 0";
  if (!(azimuth_bin_deg > 0.0 && azimuth_bin_deg <= 10.0))
    return "azimuth_bin_deg must be in (0, 10]";
  if (!(elevation_bin_deg > 0.0 && elevation_bin_deg <= 10.0)) {
    return "elevation_bin_deg must be in (0, 10]";
  }
  if (num_threads < 1) return "num_threads must be >= 1";
  return "";
}

std::vector<std::uint8_t> FreeSpaceFromVelodyne(const KittiRawDrive& drive,
                                                const std::vector<CameraView>& views,
                                                const std::vector<Eigen::Vector3d>& samples,
                                                double max_range_m,
                                                const ArtifactOptions& options) {
  const PinholeIntrinsics& intrinsics = drive.Intrinsics();
  std::vector<std::uint8_t> free_space(samples.size(), 0);
  for (const CameraView& view : views) {
    const RangeImage image(drive.LoadVelodyne(view.frame), options);
    const Rigid3d velodyne_from_world = drive.WorldFromVelodyne(view.frame).inverse();
    ParallelFor(samples.size(), options.num_threads, [&](std::size_t k) {
      if (free_space[k] == kFreeSpace) return;
      const Eigen::Vector3d in_camera = view.camera_from_world * samples[k];
      if (in_camera.norm() > max_range_m) return;
      const auto pixel = intrinsics.Project(in_camera);
      if (!pixel || !intrinsics.Contains(*pixel)) return;
      const Eigen::Vector3d p = velodyne_from_world * samples[k];
      const double measured = image.NearestAround(p);
      if (measured <= 0.0 || !std::isfinite(measured)) return;
      const double margin =
          options.free_space_margin_m + options.free_space_margin_relative * measured;
      const double range = p.norm();
      if (range < measured - margin) {
        free_space[k] = kFreeSpace;
      } else if (range <= measured + margin) {
        free_space[k] = kObserved;
      }
    });
  }
  return free_space;
}

std::vector<std::uint8_t> FreeSpaceFromSurface(const TriangleMesh& surface,
                                               const PinholeIntrinsics& intrinsics,
                                               const std::vector<CameraView>& views,
                                               const std::vector<Eigen::Vector3d>& samples,
                                               double max_range_m, const ArtifactOptions& options) {
  std::vector<std::uint8_t> free_space(samples.size(), 0);
  for (const CameraView& view : views) {
    const DepthImage depth = RenderDepth(surface, intrinsics, view.camera_from_world);
    ParallelFor(samples.size(), options.num_threads, [&](std::size_t k) {
      if (free_space[k] == kFreeSpace) return;
      const Eigen::Vector3d p = view.camera_from_world * samples[k];
      if (p.norm() > max_range_m) return;
      const auto pixel = intrinsics.Project(p);
      if (!pixel || !intrinsics.Contains(*pixel)) return;
      const int u = std::clamp(static_cast<int>(std::lround(pixel->x())), 0, depth.width - 1);
      const int v = std::clamp(static_cast<int>(std::lround(pixel->y())), 0, depth.height - 1);
      // The nearest surface around the pixel: a sample on a silhouette edge
      // may round to a pixel that sees the background.
      double measured = std::numeric_limits<double>::infinity();
      for (int dv = -1; dv <= 1; ++dv) {
        for (int du = -1; du <= 1; ++du) {
          const int uu = u + du;
          const int vv = v + dv;
          if (uu < 0 || vv < 0 || uu >= depth.width || vv >= depth.height) continue;
          measured = std::min(measured, static_cast<double>(depth.DepthAt(uu, vv)));
        }
      }
      if (!std::isfinite(measured)) return;  // open sky: no surface to see through to
      const double margin =
          options.free_space_margin_m + options.free_space_margin_relative * measured;
      if (p.z() < measured - margin) {
        free_space[k] = kFreeSpace;
      } else if (p.z() <= measured + margin) {
        free_space[k] = kObserved;
      }
    });
  }
  return free_space;
}

ArtifactReport CountArtifacts(const TriangleMesh& mesh, const SurfaceSamples& samples,
                              const std::vector<std::uint8_t>& free_space,
                              const std::vector<CameraView>& views,
                              const ArtifactOptions& options) {
  ArtifactReport report;
  std::vector<std::uint32_t> total(mesh.triangles.size(), 0);
  std::vector<std::uint32_t> in_free(mesh.triangles.size(), 0);
  for (std::size_t k = 0; k < samples.points.size(); ++k) {
    ++total[samples.triangles[k]];
    if (free_space[k] == kFreeSpace) {
      ++in_free[samples.triangles[k]];
      ++report.free_space_samples;
    }
  }
  report.free_space_area_m2 =
      static_cast<double>(report.free_space_samples) * samples.area_per_sample_m2;

  // Flagged triangles, joined through shared edges.
  std::vector<std::uint32_t> parent(mesh.triangles.size());
  std::iota(parent.begin(), parent.end(), 0U);
  auto find = [&](std::uint32_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  std::vector<std::tuple<std::uint32_t, std::uint32_t, std::uint32_t>> edges;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (total[t] == 0 || 2 * in_free[t] < total[t]) continue;
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t a = mesh.triangles[t][e];
      const std::uint32_t b = mesh.triangles[t][(e + 1) % 3];
      edges.emplace_back(std::min(a, b), std::max(a, b), static_cast<std::uint32_t>(t));
    }
  }
  std::sort(edges.begin(), edges.end());
  for (std::size_t i = 1; i < edges.size(); ++i) {
    if (std::get<0>(edges[i]) == std::get<0>(edges[i - 1]) &&
        std::get<1>(edges[i]) == std::get<1>(edges[i - 1])) {
      parent[find(std::get<2>(edges[i]))] = find(std::get<2>(edges[i - 1]));
    }
  }
  std::vector<double> area(mesh.triangles.size(), 0.0);
  std::vector<std::uint8_t> on_path(mesh.triangles.size(), 0);
  std::vector<Eigen::Vector3d> path;
  for (const CameraView& view : views) path.push_back(view.world_from_camera.translation());
  for (std::size_t k = 0; k < samples.points.size(); ++k) {
    const std::uint32_t t = samples.triangles[k];
    if (total[t] == 0 || 2 * in_free[t] < total[t]) continue;
    const std::uint32_t root = find(t);
    area[root] += samples.area_per_sample_m2;
    if (on_path[root] == 0 && !path.empty() &&
        DistanceToPolyline(samples.points[k], path) <= options.path_radius_m) {
      on_path[root] = 1;
    }
  }
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (find(static_cast<std::uint32_t>(t)) != t || area[t] <= 0.0 ||
        area[t] < options.min_area_m2) {
      continue;
    }
    ++report.artifacts;
    report.artifacts_on_path += on_path[t];
    report.artifact_areas_m2.push_back(area[t]);
  }
  std::sort(report.artifact_areas_m2.rbegin(), report.artifact_areas_m2.rend());
  return report;
}

}  // namespace edgecarve::eval
