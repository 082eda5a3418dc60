#include "tools/eval/free_space.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/intersections.h>
#include <CGAL/version.h>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/common/parallel.h"
#include "tools/eval/render.h"

namespace edgecarve::eval {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using CgalPoint = Kernel::Point_3;
using CgalTriangle = Kernel::Triangle_3;
using TriangleIterator = std::vector<CgalTriangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, TriangleIterator>;
using Traits = CGAL::AABB_traits<Kernel, Primitive>;
using Tree = CGAL::AABB_tree<Traits>;

CgalPoint ToCgal(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }
Eigen::Vector3d ToEigen(const CgalPoint& p) { return {p.x(), p.y(), p.z()}; }

template <typename T, typename Variant>
const T* GetIf(const Variant& v) {
#if CGAL_VERSION_MAJOR >= 6
  return std::get_if<T>(&v);
#else
  return boost::get<T>(&v);
#endif
}

// Band of a range: edges[i] <= range < edges[i + 1]; the last band also
// takes everything above it, the first everything below.
std::size_t BandOf(double range, const std::vector<double>& edges) {
  const std::size_t bands = edges.size() - 1;
  for (std::size_t i = 1; i < bands; ++i) {
    if (range < edges[i]) return i - 1;
  }
  return bands - 1;
}

RayTestReport EmptyReport(const std::vector<CameraView>& views, const FreeSpaceOptions& options) {
  RayTestReport report;
  report.band_edges_m = options.band_edges_m;
  report.bands.resize(options.band_edges_m.size() - 1);
  for (const CameraView& view : views) report.per_frame.push_back({view.frame, {}});
  return report;
}

void RankWorst(RayTestReport* report, std::size_t count) {
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < report->per_frame.size(); ++i) {
    if (report->per_frame[i].counts.rays() > 0) order.push_back(i);
  }
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return report->per_frame[a].counts.BlockedShare() > report->per_frame[b].counts.BlockedShare();
  });
  if (order.size() > count) order.resize(count);
  report->worst = std::move(order);
}

void Record(RayTestReport* report, std::size_t view, double range, RayClass c) {
  report->overall.Add(c);
  report->bands[BandOf(range, report->band_edges_m)].Add(c);
  report->per_frame[view].counts.Add(c);
}

bool InImage(const PinholeIntrinsics& intrinsics, const Rigid3d& camera_from_world,
             const Eigen::Vector3d& point_in_world, double max_range_m, Eigen::Vector2d* pixel) {
  const Eigen::Vector3d p = camera_from_world * point_in_world;
  if (p.squaredNorm() > max_range_m * max_range_m) return false;
  const auto projected = intrinsics.Project(p);
  if (!projected || !intrinsics.Contains(*projected)) return false;
  *pixel = *projected;
  return true;
}

double Median(std::vector<double> values) {
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + mid, values.end());
  double median = values[mid];
  if (values.size() % 2 == 0) {
    median = 0.5 * (median + *std::max_element(values.begin(), values.begin() + mid));
  }
  return median;
}

}  // namespace

BodyBox BodyBox::ForCameraHeight(double camera_height_m) {
  BodyBox box;
  box.y_min = 0.0;
  box.y_max = camera_height_m - 0.25;
  return box;
}

bool BodyBox::Contains(const Eigen::Vector3d& p) const {
  return p.x() >= x_min && p.x() <= x_max && p.y() >= y_min && p.y() <= y_max && p.z() >= z_min &&
         p.z() <= z_max;
}

std::string BodyBox::Check() const {
  if (!(x_min < x_max && y_min < y_max && z_min < z_max)) {
    return "body box needs x_min < x_max, y_min < y_max and z_min < z_max";
  }
  return "";
}

std::string FreeSpaceOptions::Check() const {
  if (!(tau_m >= 0.0)) return "free-space tau must be >= 0";
  if (!(max_range_m > 0.0)) return "max_range_m must be > 0";
  if (band_edges_m.size() < 2) return "band_edges_m needs at least two edges";
  for (std::size_t i = 1; i < band_edges_m.size(); ++i) {
    if (!(band_edges_m[i] > band_edges_m[i - 1])) return "band_edges_m must increase";
  }
  if (ray_stride < 1) return "ray_stride must be >= 1";
  if (gt_pixel_step < 1) return "gt_pixel_step must be >= 1";
  if (!(corridor_cell_m2 > 0.0)) return "corridor_cell_m2 must be > 0";
  if (!(default_camera_height_m > 0.25)) return "default_camera_height_m must be > 0.25";
  if (num_threads < 1) return "num_threads must be >= 1";
  return "";
}

const char* RayClassName(RayClass c) {
  switch (c) {
    case RayClass::kBlocked:
      return "blocked";
    case RayClass::kAgree:
      return "agree";
    case RayClass::kBeyond:
      return "beyond";
  }
  return "beyond";
}

RayClass ClassifyRay(std::optional<double> first_hit_m, double return_m, double tau_m) {
  if (!first_hit_m) return RayClass::kBeyond;
  if (*first_hit_m < return_m - tau_m) return RayClass::kBlocked;
  if (*first_hit_m <= return_m + tau_m) return RayClass::kAgree;
  return RayClass::kBeyond;
}

void ClassCounts::Add(RayClass c) {
  switch (c) {
    case RayClass::kBlocked:
      ++blocked;
      break;
    case RayClass::kAgree:
      ++agree;
      break;
    case RayClass::kBeyond:
      ++beyond;
      break;
  }
}

double ClassCounts::BlockedShare() const {
  return rays() > 0 ? static_cast<double>(blocked) / static_cast<double>(rays()) : 0.0;
}
double ClassCounts::AgreeShare() const {
  return rays() > 0 ? static_cast<double>(agree) / static_cast<double>(rays()) : 0.0;
}
double ClassCounts::BeyondShare() const {
  return rays() > 0 ? static_cast<double>(beyond) / static_cast<double>(rays()) : 0.0;
}

struct MeshRayCaster::Impl {
  std::vector<CgalTriangle> triangles;
  std::vector<std::uint32_t> mesh_index;  // the mesh triangle of each entry
  Tree tree;
};

MeshRayCaster::MeshRayCaster(const TriangleMesh& mesh) : impl_(std::make_unique<Impl>()) {
  impl_->triangles.reserve(mesh.triangles.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    for (const std::uint32_t v : tri) {
      if (v >= mesh.vertices.size()) {
        throw std::invalid_argument("triangle " + std::to_string(t) + " has vertex index " +
                                    std::to_string(v) + " of " +
                                    std::to_string(mesh.vertices.size()));
      }
    }
    CgalTriangle triangle(ToCgal(mesh.vertices[tri[0]]), ToCgal(mesh.vertices[tri[1]]),
                          ToCgal(mesh.vertices[tri[2]]));
    // Zero area: it can block no ray of positive measure, and CGAL's
    // ray-triangle test requires a proper triangle.
    if (triangle.is_degenerate()) continue;
    impl_->triangles.push_back(triangle);
    impl_->mesh_index.push_back(static_cast<std::uint32_t>(t));
  }
  impl_->tree.rebuild(impl_->triangles.cbegin(), impl_->triangles.cend());
  // Built here, once: the tree builds lazily otherwise, which concurrent
  // queries must not race on.
  impl_->tree.build();
}

MeshRayCaster::~MeshRayCaster() = default;

bool MeshRayCaster::empty() const { return impl_->triangles.empty(); }

std::optional<RayHit> MeshRayCaster::FirstHit(const Eigen::Vector3d& origin,
                                              const Eigen::Vector3d& through) const {
  if (impl_->triangles.empty() || origin == through) return std::nullopt;
  const CgalPoint source = ToCgal(origin);
  const Kernel::Ray_3 ray(source, ToCgal(through));
  const auto hit = impl_->tree.first_intersection(ray);
  if (!hit) return std::nullopt;
  RayHit result;
  if (const auto* point = GetIf<CgalPoint>(hit->first)) {
    result.point = ToEigen(*point);
  } else if (const auto* segment = GetIf<Kernel::Segment_3>(hit->first)) {
    const Eigen::Vector3d a = ToEigen(segment->source());
    const Eigen::Vector3d b = ToEigen(segment->target());
    result.point = (a - origin).squaredNorm() <= (b - origin).squaredNorm() ? a : b;
  } else {
    return std::nullopt;
  }
  result.distance_m = (result.point - origin).norm();
  result.triangle = impl_->mesh_index[hit->second - impl_->triangles.cbegin()];
  return result;
}

LaserScan DriveLaserScan(const KittiRawDrive& drive, std::size_t frame) {
  const VelodyneScan scan = drive.LoadVelodyne(frame);
  const Rigid3d world_from_velodyne = drive.WorldFromVelodyne(frame);
  LaserScan out;
  out.centre_in_world = world_from_velodyne.translation();
  out.points_in_world.reserve(scan.points_in_velodyne.size());
  for (const Eigen::Vector3f& p : scan.points_in_velodyne) {
    out.points_in_world.push_back(world_from_velodyne * p.cast<double>());
  }
  return out;
}

LaserRayTests LaserFreeSpace(const std::vector<CameraView>& views,
                             const PinholeIntrinsics& intrinsics,
                             const std::function<LaserScan(std::size_t)>& scan,
                             const MeshRayCaster& mesh, const FreeSpaceOptions& options) {
  if (const std::string reason = options.Check(); !reason.empty()) {
    throw std::invalid_argument("free-space options: " + reason);
  }
  LaserRayTests tests;
  tests.laser = EmptyReport(views, options);
  tests.camera = EmptyReport(views, options);
  for (std::size_t i = 0; i < views.size(); ++i) {
    const CameraView& view = views[i];
    const LaserScan s = scan(i);
    const Eigen::Vector3d camera_centre = view.world_from_camera.translation();
    std::vector<const Eigen::Vector3d*> kept;
    std::vector<Eigen::Vector2d> pixels;
    std::size_t in_view = 0;
    for (const Eigen::Vector3d& p : s.points_in_world) {
      Eigen::Vector2d pixel;
      if (!InImage(intrinsics, view.camera_from_world, p, options.max_range_m, &pixel)) continue;
      if (in_view++ % options.ray_stride != 0) continue;
      // A return at the laser centre itself gives no ray.
      if ((p - s.centre_in_world).squaredNorm() < 1e-12) continue;
      kept.push_back(&p);
      pixels.push_back(pixel);
    }
    const std::size_t base = tests.rays.size();
    tests.rays.resize(base + kept.size());
    ParallelFor(kept.size(), options.num_threads, [&](std::size_t k) {
      const Eigen::Vector3d& p = *kept[k];
      LaserRay& ray = tests.rays[base + k];
      ray.view = static_cast<std::uint32_t>(i);
      ray.u = static_cast<float>(pixels[k].x());
      ray.v = static_cast<float>(pixels[k].y());
      const auto laser_hit = mesh.FirstHit(s.centre_in_world, p);
      ray.laser = ClassifyRay(laser_hit ? std::optional(laser_hit->distance_m) : std::nullopt,
                              (p - s.centre_in_world).norm(), options.tau_m);
      if (ray.laser == RayClass::kBlocked) ray.laser_hit = laser_hit->point.cast<float>();
      const auto camera_hit = mesh.FirstHit(camera_centre, p);
      ray.camera = ClassifyRay(camera_hit ? std::optional(camera_hit->distance_m) : std::nullopt,
                               (p - camera_centre).norm(), options.tau_m);
    });
    for (std::size_t k = 0; k < kept.size(); ++k) {
      const Eigen::Vector3d& p = *kept[k];
      const LaserRay& ray = tests.rays[base + k];
      Record(&tests.laser, i, (p - s.centre_in_world).norm(), ray.laser);
      Record(&tests.camera, i, (p - camera_centre).norm(), ray.camera);
    }
  }
  RankWorst(&tests.laser, options.worst_frames);
  RankWorst(&tests.camera, options.worst_frames);
  return tests;
}

RayTestReport SurfaceFreeSpace(const TriangleMesh& surface, const PinholeIntrinsics& intrinsics,
                               const std::vector<CameraView>& views, const MeshRayCaster& mesh,
                               const FreeSpaceOptions& options) {
  if (const std::string reason = options.Check(); !reason.empty()) {
    throw std::invalid_argument("free-space options: " + reason);
  }
  RayTestReport report = EmptyReport(views, options);
  const int step = options.gt_pixel_step;
  for (std::size_t i = 0; i < views.size(); ++i) {
    const CameraView& view = views[i];
    const DepthImage depth = RenderDepth(surface, intrinsics, view.camera_from_world);
    std::vector<Eigen::Vector3d> targets;  // point_in_world
    for (int v = 0; v < depth.height; v += step) {
      for (int u = 0; u < depth.width; u += step) {
        const double z = depth.DepthAt(u, v);
        if (!std::isfinite(z)) continue;
        const Eigen::Vector3d p((u - intrinsics.cx) / intrinsics.fx * z,
                                (v - intrinsics.cy) / intrinsics.fy * z, z);
        if (p.norm() > options.max_range_m) continue;
        targets.push_back(view.world_from_camera * p);
      }
    }
    const Eigen::Vector3d centre = view.world_from_camera.translation();
    std::vector<RayClass> classes(targets.size(), RayClass::kBeyond);
    ParallelFor(targets.size(), options.num_threads, [&](std::size_t k) {
      const auto hit = mesh.FirstHit(centre, targets[k]);
      classes[k] = ClassifyRay(hit ? std::optional(hit->distance_m) : std::nullopt,
                               (targets[k] - centre).norm(), options.tau_m);
    });
    for (std::size_t k = 0; k < targets.size(); ++k) {
      Record(&report, i, (targets[k] - centre).norm(), classes[k]);
    }
  }
  RankWorst(&report, options.worst_frames);
  return report;
}

CorridorReport DrivenCorridor(const TriangleMesh& mesh,
                              const std::vector<Rigid3d>& world_from_cameras, const BodyBox& box,
                              double cell_m2) {
  if (const std::string reason = box.Check(); !reason.empty()) {
    throw std::invalid_argument(reason);
  }
  if (!(cell_m2 > 0.0)) throw std::invalid_argument("corridor cell must be > 0");
  CorridorReport report;
  report.box = box;
  struct Placed {
    Rigid3d camera_from_world;
    Eigen::AlignedBox3d world_bounds;
  };
  std::vector<Placed> placed;
  for (const Rigid3d& world_from_camera : world_from_cameras) {
    Placed p{world_from_camera.inverse(), {}};
    for (int corner = 0; corner < 8; ++corner) {
      const Eigen::Vector3d c((corner & 1) ? box.x_max : box.x_min,
                              (corner & 2) ? box.y_max : box.y_min,
                              (corner & 4) ? box.z_max : box.z_min);
      p.world_bounds.extend(world_from_camera * c);
    }
    placed.push_back(p);
  }
  const CGAL::Bbox_3 local(box.x_min, box.y_min, box.z_min, box.x_max, box.y_max, box.z_max);
  std::vector<std::size_t> touching;
  for (const auto& tri : mesh.triangles) {
    const Eigen::Vector3d& a = mesh.vertices[tri[0]];
    const Eigen::Vector3d& b = mesh.vertices[tri[1]];
    const Eigen::Vector3d& c = mesh.vertices[tri[2]];
    Eigen::AlignedBox3d bounds(a);
    bounds.extend(b);
    bounds.extend(c);
    // A zero-area triangle adds no area and is not counted as touching.
    if (CgalTriangle(ToCgal(a), ToCgal(b), ToCgal(c)).is_degenerate()) continue;
    touching.clear();
    bool whole = false;
    for (std::size_t k = 0; k < placed.size(); ++k) {
      if (!placed[k].world_bounds.intersects(bounds)) continue;
      const Eigen::Vector3d la = placed[k].camera_from_world * a;
      const Eigen::Vector3d lb = placed[k].camera_from_world * b;
      const Eigen::Vector3d lc = placed[k].camera_from_world * c;
      // Degenerate in world coordinates was excluded; a rigid motion in
      // double precision may still flatten a sliver, which then cannot touch.
      const CgalTriangle local_triangle(ToCgal(la), ToCgal(lb), ToCgal(lc));
      if (local_triangle.is_degenerate()) continue;
      if (!CGAL::do_intersect(local_triangle, local)) continue;
      touching.push_back(k);
      // A box is convex: all three corners inside means all of it.
      if (box.Contains(la) && box.Contains(lb) && box.Contains(lc)) whole = true;
    }
    if (touching.empty()) continue;
    ++report.triangles;
    const double area = 0.5 * (b - a).cross(c - a).norm();
    if (whole) {
      report.area_m2 += area;
      continue;
    }
    // n x n equal sub-triangles of the barycentric grid, each inside the
    // union when its centroid is inside some touching box.
    const auto n = static_cast<int>(std::clamp(std::ceil(std::sqrt(area / cell_m2)), 1.0, 2048.0));
    const double sub_area = area / (static_cast<double>(n) * n);
    const Eigen::Vector3d ab = (b - a) / n;
    const Eigen::Vector3d ac = (c - a) / n;
    std::size_t inside = 0;
    auto in_union = [&](const Eigen::Vector3d& p) {
      for (const std::size_t k : touching) {
        if (box.Contains(placed[k].camera_from_world * p)) return true;
      }
      return false;
    };
    for (int i = 0; i < n; ++i) {
      for (int j = 0; i + j < n; ++j) {
        // "Up" sub-triangle (i, j), (i + 1, j), (i, j + 1).
        if (in_union(a + (i + 1.0 / 3.0) * ab + (j + 1.0 / 3.0) * ac)) ++inside;
        // "Down" sub-triangle (i + 1, j), (i, j + 1), (i + 1, j + 1).
        if (i + j + 2 <= n && in_union(a + (i + 2.0 / 3.0) * ab + (j + 2.0 / 3.0) * ac)) ++inside;
      }
    }
    report.area_m2 += sub_area * static_cast<double>(inside);
  }
  return report;
}

std::optional<double> EstimateCameraHeight(const std::vector<CameraView>& views,
                                           const std::function<LaserScan(std::size_t)>& scan) {
  std::vector<double> per_scan;
  for (std::size_t i = 0; i < views.size(); ++i) {
    const LaserScan s = scan(i);
    std::vector<double> below;
    for (const Eigen::Vector3d& p : s.points_in_world) {
      const Eigen::Vector3d q = views[i].camera_from_world * p;
      if (std::abs(q.x()) < 1.0 && q.z() > 4.0 && q.z() < 8.0 && q.y() > 0.8) {
        below.push_back(q.y());
      }
    }
    if (!below.empty()) per_scan.push_back(Median(std::move(below)));
  }
  if (per_scan.empty()) return std::nullopt;
  return Median(std::move(per_scan));
}

}  // namespace edgecarve::eval
