#include "tools/eval/outputs.h"

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "core/common/error.h"

namespace edgecarve::eval {
namespace {

constexpr int kMaxMapPixels = 4000;  // longest side of the top-down map
constexpr int kMarginPixels = 20;
constexpr int kBarHeightPixels = 50;

nlohmann::json StatsJson(const ErrorStats& stats) {
  return {{"count", stats.count}, {"mean_m", stats.mean}, {"median_m", stats.median},
          {"rmse_m", stats.rmse}, {"p90_m", stats.p90},   {"max_m", stats.max}};
}

std::string StatsText(const ErrorStats& s) {
  std::ostringstream out;
  out.precision(3);
  out << std::fixed << "mean " << s.mean << " m, median " << s.median << " m, RMSE " << s.rmse
      << " m, p90 " << s.p90 << " m, max " << s.max << " m (" << s.count << " points)";
  return out.str();
}

const cv::Mat& TurboTable() {
  static const cv::Mat table = [] {
    cv::Mat ramp(1, 256, CV_8UC1);
    for (int i = 0; i < 256; ++i) ramp.at<std::uint8_t>(0, i) = static_cast<std::uint8_t>(i);
    cv::Mat colored;
    cv::applyColorMap(ramp, colored, cv::COLORMAP_TURBO);
    return colored;
  }();
  return table;
}

nlohmann::json CountsJson(const ClassCounts& c) {
  return {{"rays", c.rays()},          {"blocked", c.BlockedShare()}, {"agree", c.AgreeShare()},
          {"beyond", c.BeyondShare()}, {"blocked_rays", c.blocked},   {"agree_rays", c.agree},
          {"beyond_rays", c.beyond}};
}

nlohmann::json BandsJson(const std::vector<ClassCounts>& counts, const std::vector<double>& edges) {
  nlohmann::json bands = nlohmann::json::array();
  for (std::size_t i = 0; i < counts.size(); ++i) {
    nlohmann::json band = CountsJson(counts[i]);
    // The last band also holds the few returns beyond its upper edge.
    band["min_m"] = edges[i];
    band["max_m"] = edges[i + 1];
    bands.push_back(band);
  }
  return bands;
}

nlohmann::json RayTestJson(const RayTestReport& r) {
  nlohmann::json json = CountsJson(r.overall);
  json["bands"] = BandsJson(r.bands, r.band_edges_m);
  json["depth_bands"] = BandsJson(r.depth_bands, r.band_edges_m);
  nlohmann::json per_frame = nlohmann::json::array();
  for (const FrameCounts& f : r.per_frame) {
    per_frame.push_back({{"frame", f.frame},
                         {"rays", f.counts.rays()},
                         {"blocked", f.counts.BlockedShare()},
                         {"agree", f.counts.AgreeShare()},
                         {"beyond", f.counts.BeyondShare()}});
  }
  json["per_frame"] = per_frame;
  nlohmann::json worst = nlohmann::json::array();
  for (const std::size_t i : r.worst) {
    worst.push_back({{"frame", r.per_frame[i].frame},
                     {"rays", r.per_frame[i].counts.rays()},
                     {"blocked", r.per_frame[i].counts.BlockedShare()}});
  }
  json["worst"] = worst;
  return json;
}

nlohmann::json OffSurfaceJson(const OffSurfaceReport& r) {
  return {{"distance_m", r.distance_m},
          {"rays", r.off_surface},
          {"share", r.Share()},
          {"share_of_blocked", r.ShareOfBlocked()},
          {"worst_frame", {{"frame", r.worst_frame}, {"share", r.worst_share}}}};
}

nlohmann::json FreeSpaceJson(const FreeSpaceReport& f) {
  nlohmann::json json = {
      {"tau_m", f.tau_m},
      {"ray_stride", f.ray_stride},
      {"laser", f.laser ? RayTestJson(*f.laser) : nlohmann::json()},
      {"camera", f.camera ? RayTestJson(*f.camera) : nlohmann::json()},
      {"gt_surface", f.gt_surface ? RayTestJson(*f.gt_surface) : nlohmann::json()},
      {"laser_off_surface",
       f.laser_off_surface ? OffSurfaceJson(*f.laser_off_surface) : nlohmann::json()},
      {"pictures", f.pictures},
      {"seconds", f.seconds},
  };
  if (f.gt_surface) json["gt_surface"]["pixel_step"] = f.gt_pixel_step;
  if (f.corridor) {
    const CorridorReport& c = *f.corridor;
    json["corridor"] = {{"area_m2", c.area_m2},
                        {"triangles", c.triangles},
                        {"frames",
                         {{"first", c.first_frame},
                          {"last", c.last_frame},
                          {"count", c.last_frame - c.first_frame}}},
                        {"body_box_m", c.box.AsArray()},
                        {"camera_height_m", f.camera_height_source == "body_box"
                                                ? nlohmann::json()
                                                : nlohmann::json(f.camera_height_m)},
                        {"camera_height_source", f.camera_height_source}};
  } else {
    json["corridor"] = nullptr;
  }
  return json;
}

std::string Percent(double share) {
  std::ostringstream out;
  out.precision(1);
  out << std::fixed << 100.0 * share << " %";
  return out.str();
}

std::string RayTestText(const char* name, const RayTestReport& r) {
  std::ostringstream out;
  out << "  " << name << r.overall.rays() << " rays: blocked " << Percent(r.overall.BlockedShare())
      << ", agree " << Percent(r.overall.AgreeShare()) << ", beyond "
      << Percent(r.overall.BeyondShare()) << "\n";
  auto bands = [&](const char* what, const std::vector<ClassCounts>& counts) {
    out << "               blocked by " << what << ":";
    for (std::size_t i = 0; i < counts.size(); ++i) {
      out << (i == 0 ? " " : ", ") << r.band_edges_m[i] << "-" << r.band_edges_m[i + 1] << " m "
          << Percent(counts[i].BlockedShare()) << " (" << counts[i].rays() << ")";
    }
    out << "\n";
  };
  bands("range", r.bands);
  bands("camera depth", r.depth_bands);
  out << "               worst frames:";
  for (const std::size_t i : r.worst) {
    out << " " << r.per_frame[i].frame << " (" << Percent(r.per_frame[i].counts.BlockedShare())
        << ")";
  }
  out << "\n";
  return out.str();
}

}  // namespace

nlohmann::json MoverCountsJson(const MoversReport& m) {
  nlohmann::json counts = nlohmann::json::array();
  for (const auto& c : m.mesh_points_by_mover) {
    counts.push_back({{"id", c.id}, {"kind", c.kind}, {"mesh_points", c.mesh_points}});
  }
  return counts;
}

nlohmann::json MoversJson(const MoversReport& m) {
  return {{"file", m.file},
          {"movers", m.movers},
          {"boxes", m.boxes},
          {"near_m", m.options.near_m},
          {"static_clearance_m",
           m.have_static ? nlohmann::json(m.options.static_clearance_m) : nlohmann::json()},
          {"map_points", m.have_map ? nlohmann::json(m.map_points) : nlohmann::json()},
          {"map_points_on_movers",
           m.have_map ? nlohmann::json(m.map_points_on_movers) : nlohmann::json()},
          {"mesh_points", m.have_map ? nlohmann::json(m.mesh_points) : nlohmann::json()},
          {"mesh_points_on_movers",
           m.have_map ? nlohmann::json(m.mesh_points_on_movers) : nlohmann::json()},
          {"mesh_point_ids_on_movers", m.mesh_point_ids_on_movers},
          {"mesh_points_by_mover", MoverCountsJson(m)},
          {"removed", m.have_removed ? nlohmann::json{{"points", m.removed},
                                                      {"on_movers", m.removed_on_movers},
                                                      {"not_in_map", m.removed_unknown}}
                                     : nlohmann::json()},
          {"past_area_m2", m.past_area_m2},
          {"end_area_m2", m.end_area_m2},
          {"seconds", m.seconds}};
}

std::string SummaryText(const RunInfo& info, const GroundTruth& gt, const EvalResult& r,
                        const FreeSpaceReport* free_space, const MoversReport* movers) {
  std::ostringstream out;
  out.precision(3);
  out << std::fixed;
  out << "edgecarve-eval: " << info.mesh << "\n";
  out << "  drive        " << info.drive << ", frames " << info.first_frame << ":"
      << info.last_frame << " (" << gt.views.size() << " frames)\n";
  out << "  ground truth "
      << (gt.source == "gt_mesh" ? "exact surface " + info.gt_mesh : std::string("Velodyne scans"))
      << ": " << gt.points.size() << " points (" << info.gt_raw_points << " before " << info.voxel_m
      << " m voxels), range <= " << info.max_range_m << " m\n";
  out << "  mesh         " << r.topology.triangles << " triangles, " << r.mesh_area_m2 << " m^2, "
      << r.mesh_samples << " samples (" << r.mesh_samples_in_view << " in view";
  if (r.reverse_cropped) out << ", " << r.mesh_samples_reverse << " observed by the sensor";
  out << ")\n";
  out << "  gt -> mesh   " << StatsText(r.gt_to_mesh) << "\n";
  out << "  mesh -> gt   " << StatsText(r.mesh_to_gt) << " against " << r.reverse_reference << "\n";
  out << "  F-score      " << r.fscore << " at " << r.threshold_m << " m (precision " << r.precision
      << ", recall " << r.recall << ")\n";
  out << "  topology     " << r.topology.Summary() << "\n";
  if (r.artifacts) {
    out << "  artifacts    " << r.artifacts->artifacts << " critical artifacts ("
        << r.artifacts->artifacts_on_path << " on the camera path), "
        << r.artifacts->free_space_area_m2 << " m^2 of mesh in observed free space\n";
  }
  if (free_space != nullptr) {
    const FreeSpaceReport& f = *free_space;
    out << "  free space   tau " << f.tau_m << " m";
    if (f.ray_stride > 1) out << ", every " << f.ray_stride << "th return";
    out << "\n";
    if (f.laser) out << RayTestText("laser rays   ", *f.laser);
    if (f.laser_off_surface) {
      const OffSurfaceReport& o = *f.laser_off_surface;
      out << "  off surface  " << Percent(o.Share()) << " of the laser rays blocked farther than "
          << o.distance_m << " m from the ground truth (" << Percent(o.ShareOfBlocked())
          << " of the blocked; the rest graze a true surface), worst frame " << o.worst_frame
          << " (" << Percent(o.worst_share) << ")\n";
    }
    if (f.camera) out << RayTestText("camera rays  ", *f.camera);
    if (f.gt_surface) out << RayTestText("gt surface   ", *f.gt_surface);
    if (f.corridor) {
      const CorridorReport& c = *f.corridor;
      out << "  corridor     " << c.area_m2 << " m^2 of mesh, " << c.triangles
          << " triangles, in the body box swept over frames " << c.first_frame << ":"
          << c.last_frame;
      if (f.camera_height_source != "body_box") {
        out << " (camera " << f.camera_height_m << " m above the road, from "
            << f.camera_height_source << ")";
      }
      out << "\n";
    }
    for (const std::string& picture : f.pictures) out << "  picture      " << picture << "\n";
    out << "  free space   " << f.seconds << " s\n";
  }
  if (movers != nullptr) {
    const MoversReport& m = *movers;
    out << "  movers       " << m.movers << " movers, " << m.boxes << " boxes in frames "
        << m.first_frame << ":" << m.last_frame << " (" << m.file << ")\n";
    if (m.have_map) {
      out << "  on movers    " << m.mesh_points_on_movers << " of " << m.mesh_points
          << " mesh points (" << m.map_points_on_movers << " of " << m.map_points
          << " map points)\n";
      if (!m.mesh_points_by_mover.empty()) {
        out << "  by mover    ";
        for (const auto& c : m.mesh_points_by_mover) {
          out << " " << c.kind << " " << c.id << ": " << c.mesh_points;
        }
        out << "\n";
      }
    }
    if (m.have_removed) {
      out << "  removed      " << m.removed << " points removed as moving, " << m.removed_on_movers
          << " of them on movers";
      if (m.removed_unknown > 0) out << ", " << m.removed_unknown << " not in the map";
      out << "\n";
    }
    out << "  mover past   " << m.past_area_m2 << " m^2 of mesh within " << m.options.near_m
        << " m of a mover's past boxes";
    if (m.have_static)
      out << ", off the static surface by > " << m.options.static_clearance_m << " m";
    out << " (" << m.end_area_m2 << " m^2 near the final boxes, not counted)\n";
  }
  for (const std::string& note : info.notes) out << "  note         " << note << "\n";
  out << "  time         " << info.seconds << " s\n";
  return out.str();
}

std::string JsonLine(const RunInfo& info, const GroundTruth& gt, const EvalResult& r,
                     const FreeSpaceReport* free_space, const MoversReport* movers) {
  const TopologyReport& t = r.topology;
  nlohmann::json json = {
      {"class", "EVAL"},
      {"drive", info.drive},
      {"mesh", info.mesh},
      {"ground_truth", gt.source},
      {"gt_mesh", info.gt_mesh},
      {"frames",
       {{"first", info.first_frame}, {"last", info.last_frame}, {"count", gt.views.size()}}},
      {"gt_points", gt.points.size()},
      {"gt_raw_points", info.gt_raw_points},
      {"voxel_m", info.voxel_m},
      {"max_range_m", info.max_range_m},
      {"gt_to_mesh", StatsJson(r.gt_to_mesh)},
      {"mesh_to_gt", StatsJson(r.mesh_to_gt)},
      {"reverse_reference", r.reverse_reference},
      {"threshold_m", r.threshold_m},
      {"precision", r.precision},
      {"recall", r.recall},
      {"fscore", r.fscore},
      {"mesh_area_m2", r.mesh_area_m2},
      {"mesh_samples", r.mesh_samples},
      {"mesh_samples_in_view", r.mesh_samples_in_view},
      {"mesh_samples_reverse", r.mesh_samples_reverse},
      {"reverse_cropped", r.reverse_cropped},
      {"topology",
       {{"vertices", t.vertices},
        {"triangles", t.triangles},
        {"components", t.components},
        {"boundary_edges", t.boundary_edges},
        {"non_manifold_edges", t.non_manifold_edges},
        {"non_manifold_vertices", t.non_manifold_vertices},
        {"inconsistent_edges", t.inconsistent_edges},
        {"degenerate_triangles", t.degenerate_triangles},
        {"invalid_indices", t.invalid_indices},
        {"unreferenced_vertices", t.unreferenced_vertices},
        {"manifold", t.IsManifold()},
        {"oriented_manifold", t.IsOrientedManifold()}}},
      {"artifacts", r.artifacts
                        ? nlohmann::json{{"count", r.artifacts->artifacts},
                                         {"on_camera_path", r.artifacts->artifacts_on_path},
                                         {"free_space_samples", r.artifacts->free_space_samples},
                                         {"free_space_area_m2", r.artifacts->free_space_area_m2},
                                         {"areas_m2", r.artifacts->artifact_areas_m2}}
                        : nlohmann::json()},
      {"free_space", free_space != nullptr ? FreeSpaceJson(*free_space) : nlohmann::json()},
      {"movers", movers != nullptr ? MoversJson(*movers) : nlohmann::json()},
      {"notes", info.notes},
      {"seconds", info.seconds},
  };
  return json.dump();
}

std::array<std::uint8_t, 3> ErrorColor(double error_m, double color_max_m) {
  const double t = color_max_m > 0.0 ? std::clamp(error_m / color_max_m, 0.0, 1.0) : 1.0;
  const auto index = static_cast<int>(std::lround(t * 255.0));
  const cv::Vec3b bgr = TurboTable().at<cv::Vec3b>(0, index);
  return {bgr[2], bgr[1], bgr[0]};
}

void WriteErrorCloud(const GroundTruth& gt, const std::vector<double>& errors, double color_max_m,
                     const PlyMetadata& metadata, const std::filesystem::path& path) {
  PlyPointCloud cloud;
  cloud.points = gt.points;
  cloud.scalars.emplace_back("error_m", std::vector<float>());
  cloud.scalars.back().second.reserve(errors.size());
  cloud.colors.reserve(errors.size());
  for (const double e : errors) {
    cloud.scalars.back().second.push_back(static_cast<float>(e));
    cloud.colors.push_back(ErrorColor(e, color_max_m));
  }
  std::ofstream out(path, std::ios::binary);
  if (!out) throw InputError(path.string(), "cannot create: " + ErrnoText(errno));
  WritePlyPointCloud(cloud, metadata, out);
}

void WriteTopDownErrorMap(const GroundTruth& gt, const std::vector<double>& errors,
                          double color_max_m, double metres_per_pixel,
                          const std::filesystem::path& path) {
  Eigen::AlignedBox2d box;
  for (const Eigen::Vector3d& p : gt.points) box.extend(p.head<2>());
  for (const CameraView& view : gt.views)
    box.extend(view.world_from_camera.translation().head<2>());
  const Eigen::Vector2d size = box.sizes();
  double scale = metres_per_pixel;
  if (size.maxCoeff() / scale > kMaxMapPixels) scale = size.maxCoeff() / kMaxMapPixels;
  const int width = static_cast<int>(std::ceil(size.x() / scale)) + 1 + 2 * kMarginPixels;
  const int map_height = static_cast<int>(std::ceil(size.y() / scale)) + 1 + 2 * kMarginPixels;
  const int height = map_height + kBarHeightPixels;
  cv::Mat picture(height, std::max(width, 320), CV_8UC3, cv::Scalar(40, 40, 40));
  cv::Mat worst(map_height, picture.cols, CV_64FC1, cv::Scalar(-1.0));
  auto to_pixel = [&](const Eigen::Vector3d& p) {
    return cv::Point(
        kMarginPixels + static_cast<int>(std::lround((p.x() - box.min().x()) / scale)),
        kMarginPixels + static_cast<int>(std::lround((box.max().y() - p.y()) / scale)));
  };
  for (std::size_t i = 0; i < gt.points.size(); ++i) {
    const cv::Point pixel = to_pixel(gt.points[i]);
    double& cell = worst.at<double>(pixel.y, pixel.x);
    if (errors[i] > cell) cell = errors[i];
  }
  for (int v = 0; v < worst.rows; ++v) {
    for (int u = 0; u < worst.cols; ++u) {
      const double e = worst.at<double>(v, u);
      if (e < 0.0) continue;
      const auto rgb = ErrorColor(e, color_max_m);
      picture.at<cv::Vec3b>(v, u) = cv::Vec3b(rgb[2], rgb[1], rgb[0]);
    }
  }
  for (std::size_t k = 1; k < gt.views.size(); ++k) {
    cv::line(picture, to_pixel(gt.views[k - 1].world_from_camera.translation()),
             to_pixel(gt.views[k].world_from_camera.translation()), cv::Scalar(255, 255, 255), 1,
             cv::LINE_AA);
  }
  // Colour bar with its scale.
  const int bar_left = kMarginPixels;
  const int bar_width = std::min(picture.cols - 2 * kMarginPixels, 256);
  const int bar_top = map_height + 8;
  for (int x = 0; x < bar_width; ++x) {
    const auto rgb = ErrorColor(color_max_m * x / std::max(bar_width - 1, 1), color_max_m);
    cv::line(picture, cv::Point(bar_left + x, bar_top), cv::Point(bar_left + x, bar_top + 12),
             cv::Scalar(rgb[2], rgb[1], rgb[0]));
  }
  std::ostringstream label;
  label.precision(2);
  label << std::fixed << "0 .. " << color_max_m << " m error; " << scale << " m/pixel";
  cv::putText(picture, label.str(), cv::Point(bar_left, bar_top + 32), cv::FONT_HERSHEY_SIMPLEX,
              0.45, cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
  if (!cv::imwrite(path.string(), picture)) throw InputError(path.string(), "cannot write PNG");
}

}  // namespace edgecarve::eval
