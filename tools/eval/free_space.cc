#include "tools/eval/free_space.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/intersections.h>
#include <CGAL/version.h>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <variant>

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
  report.depth_bands.resize(options.band_edges_m.size() - 1);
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

void Record(RayTestReport* report, std::size_t view, double range, double depth, RayClass c) {
  report->overall.Add(c);
  report->bands[BandOf(range, report->band_edges_m)].Add(c);
  report->depth_bands[BandOf(depth, report->band_edges_m)].Add(c);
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

// Convex planar polygon, corners in order (world frame).
using Polygon = std::vector<Eigen::Vector3d>;

double PolygonArea(const Polygon& polygon) {
  Eigen::Vector3d twice = Eigen::Vector3d::Zero();
  for (std::size_t i = 1; i + 1 < polygon.size(); ++i) {
    twice += (polygon[i] - polygon[0]).cross(polygon[i + 1] - polygon[0]);
  }
  return 0.5 * twice.norm();
}

// Splits a convex polygon by the plane normal . x = offset into the part
// with normal . x <= offset (inside) and the rest (outside); either may be
// left empty.
void SplitPolygon(const Polygon& polygon, const Eigen::Vector3d& normal, double offset,
                  Polygon* inside, Polygon* outside) {
  inside->clear();
  outside->clear();
  const std::size_t n = polygon.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d& p = polygon[i];
    const Eigen::Vector3d& q = polygon[(i + 1) % n];
    const double dp = normal.dot(p) - offset;
    const double dq = normal.dot(q) - offset;
    if (dp <= 0.0) inside->push_back(p);
    if (dp >= 0.0) outside->push_back(p);
    if ((dp < 0.0 && dq > 0.0) || (dp > 0.0 && dq < 0.0)) {
      const Eigen::Vector3d x = p + (dp / (dp - dq)) * (q - p);
      inside->push_back(x);
      outside->push_back(x);
    }
  }
  if (inside->size() < 3) inside->clear();
  if (outside->size() < 3) outside->clear();
}

// The body box at one pose, as six half-spaces normal . x <= offset in
// the world frame.
struct PlacedBox {
  Rigid3d camera_from_world;
  Eigen::AlignedBox3d world_bounds;
  std::array<Eigen::Vector3d, 6> normals;
  std::array<double, 6> offsets{};

  static PlacedBox Place(const BodyBox& box, const Rigid3d& world_from_camera) {
    PlacedBox placed;
    placed.camera_from_world = world_from_camera.inverse();
    for (int corner = 0; corner < 8; ++corner) {
      const Eigen::Vector3d c((corner & 1) ? box.x_max : box.x_min,
                              (corner & 2) ? box.y_max : box.y_min,
                              (corner & 4) ? box.z_max : box.z_min);
      placed.world_bounds.extend(world_from_camera * c);
    }
    // Local axis a: row a of the rotation; local = R p + t.
    const Eigen::Matrix3d r = placed.camera_from_world.linear();
    const Eigen::Vector3d t = placed.camera_from_world.translation();
    const double lower[3] = {box.x_min, box.y_min, box.z_min};
    const double upper[3] = {box.x_max, box.y_max, box.z_max};
    for (int axis = 0; axis < 3; ++axis) {
      const Eigen::Vector3d row = r.row(axis).transpose();
      placed.normals[2 * axis] = row;  // local <= upper
      placed.offsets[2 * axis] = upper[axis] - t[axis];
      placed.normals[2 * axis + 1] = -row;  // local >= lower
      placed.offsets[2 * axis + 1] = t[axis] - lower[axis];
    }
    return placed;
  }

  // The part of a convex polygon inside the box (empty when none).
  Polygon Clip(Polygon polygon) const {
    Polygon inside;
    Polygon outside;
    for (int f = 0; f < 6 && !polygon.empty(); ++f) {
      SplitPolygon(polygon, normals[f], offsets[f], &inside, &outside);
      polygon.swap(inside);
    }
    return polygon;
  }

  // Appends the part of a convex polygon outside the box, as convex pieces.
  void Subtract(Polygon polygon, std::vector<Polygon>* pieces) const {
    Polygon inside;
    Polygon outside;
    for (int f = 0; f < 6 && !polygon.empty(); ++f) {
      SplitPolygon(polygon, normals[f], offsets[f], &inside, &outside);
      if (!outside.empty()) pieces->push_back(outside);
      polygon.swap(inside);
    }
  }
};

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
      const double range = (p - s.centre_in_world).norm();
      ray.laser = ClassifyRay(laser_hit ? std::optional(laser_hit->distance_m) : std::nullopt,
                              range, options.tau_m);
      if (ray.laser == RayClass::kBlocked) {
        ray.laser_hit = laser_hit->point.cast<float>();
        ray.laser_short_m = static_cast<float>(range - laser_hit->distance_m);
      }
      const auto camera_hit = mesh.FirstHit(camera_centre, p);
      ray.camera = ClassifyRay(camera_hit ? std::optional(camera_hit->distance_m) : std::nullopt,
                               (p - camera_centre).norm(), options.tau_m);
    });
    for (std::size_t k = 0; k < kept.size(); ++k) {
      const Eigen::Vector3d& p = *kept[k];
      const LaserRay& ray = tests.rays[base + k];
      const double depth = (view.camera_from_world * p).z();
      Record(&tests.laser, i, (p - s.centre_in_world).norm(), depth, ray.laser);
      Record(&tests.camera, i, (p - camera_centre).norm(), depth, ray.camera);
    }
  }
  RankWorst(&tests.laser, options.worst_frames);
  RankWorst(&tests.camera, options.worst_frames);
  return tests;
}

double OffSurfaceReport::Share() const {
  return rays == 0 ? 0.0 : static_cast<double>(off_surface) / static_cast<double>(rays);
}

double OffSurfaceReport::ShareOfBlocked() const {
  return blocked == 0 ? 0.0 : static_cast<double>(off_surface) / static_cast<double>(blocked);
}

OffSurfaceReport BlockedOffSurface(
    const LaserRayTests& tests, const std::vector<CameraView>& views,
    const std::function<double(const Eigen::Vector3d&)>& distance_to_truth, double distance_m,
    int num_threads) {
  OffSurfaceReport report;
  report.distance_m = distance_m;
  report.rays = tests.rays.size();
  std::vector<std::uint8_t> off(tests.rays.size(), 0);
  ParallelFor(tests.rays.size(), num_threads, [&](std::size_t k) {
    const LaserRay& ray = tests.rays[k];
    if (ray.laser != RayClass::kBlocked) return;
    off[k] = distance_to_truth(ray.laser_hit.cast<double>()) > distance_m ? 1 : 0;
  });
  std::vector<std::size_t> frame_rays(views.size(), 0);
  std::vector<std::size_t> frame_off(views.size(), 0);
  for (std::size_t k = 0; k < tests.rays.size(); ++k) {
    const LaserRay& ray = tests.rays[k];
    ++frame_rays[ray.view];
    if (ray.laser == RayClass::kBlocked) ++report.blocked;
    report.off_surface += off[k];
    frame_off[ray.view] += off[k];
  }
  for (std::size_t i = 0; i < views.size(); ++i) {
    if (frame_rays[i] == 0) continue;
    const double share = static_cast<double>(frame_off[i]) / static_cast<double>(frame_rays[i]);
    if (share > report.worst_share) {
      report.worst_share = share;
      report.worst_frame = views[i].frame;
    }
  }
  return report;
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
      Record(&report, i, (targets[k] - centre).norm(), (view.camera_from_world * targets[k]).z(),
             classes[k]);
    }
  }
  RankWorst(&report, options.worst_frames);
  return report;
}

CorridorReport DrivenCorridor(const TriangleMesh& mesh,
                              const std::vector<Rigid3d>& world_from_cameras, const BodyBox& box) {
  if (const std::string reason = box.Check(); !reason.empty()) {
    throw std::invalid_argument(reason);
  }
  CorridorReport report;
  report.box = box;
  std::vector<PlacedBox> placed;
  placed.reserve(world_from_cameras.size());
  for (const Rigid3d& world_from_camera : world_from_cameras) {
    placed.push_back(PlacedBox::Place(box, world_from_camera));
  }
  const CGAL::Bbox_3 local(box.x_min, box.y_min, box.z_min, box.x_max, box.y_max, box.z_max);
  std::vector<std::size_t> touching;
  for (const auto& tri : mesh.triangles) {
    const Eigen::Vector3d& a = mesh.vertices[tri[0]];
    const Eigen::Vector3d& b = mesh.vertices[tri[1]];
    const Eigen::Vector3d& c = mesh.vertices[tri[2]];
    // A zero-area triangle adds no area and is not counted as touching.
    if (CgalTriangle(ToCgal(a), ToCgal(b), ToCgal(c)).is_degenerate()) continue;
    Eigen::AlignedBox3d bounds(a);
    bounds.extend(b);
    bounds.extend(c);
    touching.clear();
    for (std::size_t k = 0; k < placed.size(); ++k) {
      if (!placed[k].world_bounds.intersects(bounds)) continue;
      const Rigid3d& camera_from_world = placed[k].camera_from_world;
      // Exact predicates on the corners in the box's frame. A rigid motion
      // in double precision may flatten a sliver; it then cannot touch.
      const CgalTriangle in_box(ToCgal(camera_from_world * a), ToCgal(camera_from_world * b),
                                ToCgal(camera_from_world * c));
      if (in_box.is_degenerate() || !CGAL::do_intersect(in_box, local)) continue;
      touching.push_back(k);
    }
    if (touching.empty()) continue;
    ++report.triangles;
    // The union as disjoint convex pieces: the part of the triangle in box
    // k_i minus boxes k_0 .. k_{i-1}.
    for (std::size_t i = 0; i < touching.size(); ++i) {
      std::vector<Polygon> pieces = {placed[touching[i]].Clip({a, b, c})};
      for (std::size_t j = 0; j < i && !pieces.empty(); ++j) {
        std::vector<Polygon> rest;
        for (const Polygon& piece : pieces) placed[touching[j]].Subtract(piece, &rest);
        pieces = std::move(rest);
      }
      for (const Polygon& piece : pieces) report.area_m2 += PolygonArea(piece);
    }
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
