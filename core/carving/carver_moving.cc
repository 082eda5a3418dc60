// Moving points: free-space consistency over time (Romanoni & Matteucci,
// ICIAP 2015; docs/MOVING_OBJECTS.md).
//
// A point on a vehicle driving along the camera's line of sight is a
// consistent static point at a wrong depth: no test on its own track can
// reject it. Once the vehicle has gone, later cameras see what lies behind
// the place the point claims, and their rays cross the point's cells on
// their way. Such a point is removed with its rays; the triangulation is
// repaired locally: O is shrunk off the point's star (as before an
// insertion), the rays crossing the star are untraced there, the vertex is
// removed (CGAL fills the hole with fresh cells, not in O), the rays are
// walked again through the fresh cells, and the next Grow regrows O there.
// O outside the star never changes, so the surface stays a 2-manifold.
//
// The test (SeenThrough) for a point with newest own view n, against every
// live camera newer than n within max_ray_length_m: either the point lies
// in that camera's vehicle body box (the vehicle drove through it), or, over
// all those cameras, the traced rays within moving_pass_angle_deg of the
// point's direction (a per-camera index by direction, rebuilt each update)
// include at least moving_min_rays from moving_min_cameras cameras ending
// beyond the point (v would have hidden their points), on all sides of it
// (largest angular gap around it at most moving_max_gap_deg), and at most
// moving_max_level_rays ending at its depth. A static surface point is seen
// past on its free side only and has neighbours at its depth; a pole or a
// sign edge likewise; a point hidden by something nearer gets rays that end
// in front of it, which say nothing. Candidates are the inserted points
// within max_ray_length_m of the newest camera, whose rays are the new
// evidence; moving_max_checks and moving_max_removals bound the work.
#include <algorithm>
#include <cmath>

#include "core/carving/carver_impl_internal.h"
#include "core/carving/manifold_tests_internal.h"

namespace edgecarve {

using carving_internal::kLocked;
using carving_internal::kRetired;
using carving_internal::VertexKind;

namespace {

// The newest camera id among the point's live rays (its own views), or
// false when it has none left.
bool NewestView(const std::vector<std::uint32_t>& rays, const std::vector<RayRecord>& ray_records,
                const std::vector<CameraRecord>& cameras, CameraId* newest) {
  bool any = false;
  for (std::uint32_t r : rays) {
    const RayRecord& ray = ray_records[r];
    if (ray.state == RayState::kFree) continue;
    const CameraId id = cameras[ray.camera].id;
    if (!any || id > *newest) *newest = id;
    any = true;
  }
  return any;
}

constexpr double kDegree = 3.14159265358979323846 / 180.0;

std::uint64_t DirectionKey(double a, double b, double cell) {
  const auto ia = static_cast<std::int64_t>(std::floor(a / cell)) + (1 << 30);
  const auto ib = static_cast<std::int64_t>(std::floor(b / cell)) + (1 << 30);
  return (static_cast<std::uint64_t>(ia) << 32) | static_cast<std::uint64_t>(ib & 0xFFFFFFFF);
}

}  // namespace

void Carver::Impl::IndexCameraRays() {
  const double cell = std::tan(options_.moving_pass_angle_deg * kDegree);
  moving_index_.resize(cameras_.size());
  for (std::uint32_t slot = 0; slot < cameras_.size(); ++slot) {
    MovingRayIndex& index = moving_index_[slot];
    index.buckets.clear();
    const CameraRecord& cam = cameras_[slot];
    if (!cam.alive) continue;
    const Eigen::Vector3d c(cam.center.x(), cam.center.y(), cam.center.z());
    for (std::uint64_t entry : cam.rays) {
      if (!CameraEntryLive(entry)) continue;
      const auto r = static_cast<std::uint32_t>(entry >> 32);
      if (rays_[r].state != RayState::kTraced) continue;
      const Point& q = points_[rays_[r].point].position;
      const Eigen::Vector3d p =
          cam.world_from_camera_rotation.transpose() * (Eigen::Vector3d(q.x(), q.y(), q.z()) - c);
      if (p.z() <= 0.0) continue;
      const double length = p.norm();
      index.buckets[DirectionKey(p.x() / p.z(), p.y() / p.z(), cell)].push_back(
          {p / length, length, rays_[r].point});
    }
  }
}

bool Carver::Impl::SeenThrough(Vertex v, std::vector<Cell>* star) {
  const std::uint32_t slot = v->info().slot;
  const PointRecord& point = points_[slot];
  CameraId newest = 0;
  if (!NewestView(point.rays, rays_, cameras_, &newest)) return false;
  if (newest >= newest_camera_id_) return false;  // no later camera yet
  carving_internal::IncidentCells(dt_, v, star);
  for (const Cell& c : *star) {
    // Retired space is frozen; a hull vertex is a Steiner point's neighbour.
    if (dt_.is_infinite(c) || (c->info().flags & (kRetired | kLocked))) return false;
  }
  if (stats_.moving_checked >= options_.moving_max_checks) return false;
  ++stats_.moving_checked;

  // What each later camera saw around v's direction: rays to points
  // beyond v (v would have hidden them), at v's depth (a surface there:
  // v may be on it), or in front of v (v hidden: no evidence).
  const Eigen::Vector3d x(v->point().x(), v->point().y(), v->point().z());
  const double cell = std::tan(options_.moving_pass_angle_deg * kDegree);
  const double cos_pass = std::cos(options_.moving_pass_angle_deg * kDegree);
  const double max_range2 = options_.max_ray_length_m * options_.max_ray_length_m;
  std::vector<double>& sides = moving_angles_;
  sides.clear();
  std::size_t beyond = 0, level = 0, cameras = 0;
  for (std::uint32_t cs = 0; cs < cameras_.size(); ++cs) {
    const CameraRecord& cam = cameras_[cs];
    if (!cam.alive || cam.id <= newest) continue;
    const Eigen::Vector3d c(cam.center.x(), cam.center.y(), cam.center.z());
    if ((x - c).squaredNorm() > max_range2) continue;
    const Eigen::Vector3d p = cam.world_from_camera_rotation.transpose() * (x - c);
    // Inside the vehicle body of a later camera: the vehicle drove through
    // it (known free space, as for carving).
    if (options_.HasBody()) {
      const std::vector<double>& box = options_.body_box_m;
      if (p.x() >= box[0] && p.x() <= box[1] && p.y() >= box[2] && p.y() <= box[3] &&
          p.z() >= box[4] && p.z() <= box[5]) {
        ++stats_.moving_in_body;
        return true;
      }
    }
    if (p.z() <= 0.0) continue;
    const double depth = p.norm();
    const Eigen::Vector3d dir = p / depth;
    const double a = p.x() / p.z(), b = p.y() / p.z();
    const double margin =
        std::max(options_.moving_min_beyond_m, options_.moving_beyond_ratio * depth);
    bool any = false;
    const auto& buckets = moving_index_[cs].buckets;
    for (int da = -1; da <= 1; ++da) {
      for (int db = -1; db <= 1; ++db) {
        const auto it = buckets.find(DirectionKey(a + da * cell, b + db * cell, cell));
        if (it == buckets.end()) continue;
        for (const MovingIndexedRay& ray : it->second) {
          if (ray.point == slot || ray.direction.dot(dir) < cos_pass) continue;
          const double t = depth * ray.direction.dot(dir);  // v's depth along the ray
          if (ray.length - t >= margin) {
            ++beyond;
            any = true;
            const double ra = ray.direction.x() / ray.direction.z() - a;
            const double rb = ray.direction.y() / ray.direction.z() - b;
            if (ra != 0.0 || rb != 0.0) sides.push_back(std::atan2(rb, ra) / kDegree);
          } else if (std::abs(ray.length - t) < margin) {
            ++level;
          }
        }
      }
    }
    cameras += any ? 1 : 0;
  }
  double gap_deg = 360.0;
  std::sort(sides.begin(), sides.end());
  if (sides.size() >= 2) {
    gap_deg = 360.0 - (sides.back() - sides.front());
    for (std::size_t k = 1; k < sides.size(); ++k) {
      gap_deg = std::max(gap_deg, sides[k] - sides[k - 1]);
    }
  }
  return beyond >= options_.moving_min_rays && cameras >= options_.moving_min_cameras &&
         level <= options_.moving_max_level_rays && gap_deg <= options_.moving_max_gap_deg;
}

// Removes v (a point vertex whose star is out of O, finite and neither
// retired nor locked) with its rays; false, changing nothing, otherwise.
bool Carver::Impl::RemoveMovingVertex(Vertex v) {
  std::vector<Cell> star;
  carving_internal::IncidentCells(dt_, v, &star);
  for (const Cell& c : star) {
    if (dt_.is_infinite(c) || InO(c) || (c->info().flags & (kRetired | kLocked))) return false;
  }
  const std::uint32_t slot = v->info().slot;
  PointRecord& point = points_[slot];
  removed_as_moving_.push_back(
      {point.id, Eigen::Vector3d(point.position.x(), point.position.y(), point.position.z())});
  for (std::uint32_t r : point.rays) DeleteRay(r);
  point.rays.clear();
  const AffectedRays affected = UntraceAround(star);
  // The star's cells go: no list of this update may keep their handles.
  const std::uint32_t doomed = NewStamp();
  for (const Cell& c : star) c->info().stamp = doomed;
  auto gone = [doomed](const Cell& c) { return c->info().stamp == doomed; };
  shrunk_.erase(std::remove_if(shrunk_.begin(), shrunk_.end(), gone), shrunk_.end());
  dirty_.erase(std::remove_if(dirty_.begin(), dirty_.end(), gone), dirty_.end());
  InvalidateCellCounts(star);
  if (options_.retirement_enabled) {
    const auto it = buckets_.find(BucketKeyOf(v->point()));
    if (it != buckets_.end()) {
      auto& list = it->second;
      list.erase(std::remove(list.begin(), list.end(), v), list.end());
      if (list.empty()) buckets_.erase(it);
    }
  }
  std::vector<Cell> fresh;
  dt_.remove_and_give_new_cells(v, std::back_inserter(fresh));
  for (const Cell& c : fresh) {
    c->info() = carving_internal::CellInfo();
    c->info().id = next_cell_id_++;
    if (dt_.is_infinite(c)) continue;
    for (int i = 0; i < 4; ++i) {
      if (c->vertex(i)->info().near_retired) c->info().flags |= kLocked;
    }
  }
  FreePoint(slot);
  ++epoch_;
  RetraceAround(affected);
  // Fresh cells next to O are where O regrows (Grow's seeds).
  for (const Cell& c : fresh) {
    if (!dt_.is_infinite(c)) MarkDirty(c);
  }
  ++stats_.points_removed_moving;
  return true;
}

void Carver::Impl::RemoveMovingPoints() {
  removed_as_moving_.clear();
  // Candidates: the inserted points within max_ray_length_m of the newest
  // camera (where this update's rays are, so where a verdict can change),
  // in slot order (deterministic).
  IndexCameraRays();
  std::vector<Vertex> moving;
  std::vector<Cell> star;
  const double reach2 = options_.max_ray_length_m * options_.max_ray_length_m;
  for (std::uint32_t slot = 0; slot < points_.size(); ++slot) {
    const PointRecord& point = points_[slot];
    if (point.state != PointState::kInserted) continue;
    const Vertex v = point.vertex;
    if (v->info().near_retired) continue;
    const Eigen::Vector3d p(point.position.x(), point.position.y(), point.position.z());
    if ((p - newest_camera_).squaredNorm() > reach2) continue;
    if (moving.size() >= options_.moving_max_removals) break;
    if (SeenThrough(v, &star)) moving.push_back(v);
  }
  if (moving.empty() || dt_.number_of_vertices() < 16) return;

  // Shrink O off the stars (E = the stars plus shrink_rings vertex rings),
  // as before an insertion; one pass for all.
  {
    const StarPassScope star_pass(*this);
    const std::uint32_t region_stamp = NewStamp();
    std::vector<Cell> region;
    std::vector<Cell> targets;
    for (const Vertex& v : moving) {
      const auto [cells, size] = StarOf(v);
      star.assign(cells, cells + size);
      region.clear();
      VertexRingRegion(star, std::max(options_.shrink_rings - 1, 0), region_stamp, &region);
      for (const Cell& c : region) {
        for (int i = 0; i < 4; ++i) c->vertex(i)->info().stamp = region_stamp;
      }
      for (const Cell& c : star) {
        if (InO(c)) targets.push_back(c);
      }
    }
    if (!targets.empty()) Shrink(region_stamp, targets);
  }
  // Removing one vertex changes its neighbours' stars: each is taken again.
  // Points are identified by slot, since a removal frees its slot only.
  std::vector<std::uint32_t> slots;
  for (const Vertex& v : moving) slots.push_back(v->info().slot);
  for (std::uint32_t slot : slots) {
    const PointRecord& point = points_[slot];
    if (point.state != PointState::kInserted) continue;
    if (!RemoveMovingVertex(point.vertex)) ++stats_.moving_deferred;
  }
}

}  // namespace edgecarve
