#include "tools/eval/movers.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <unordered_map>

#include "core/common/error.h"
#include "core/common/time.h"
#include "tools/eval/distance.h"
#include "tools/eval/sampling.h"

namespace edgecarve::eval {
namespace {

Eigen::Vector3d ToLocal(const MoverBox& b, const Eigen::Vector3d& p) {
  const Eigen::Vector3d d = p - b.center;
  const double c = std::cos(b.yaw_rad), s = std::sin(b.yaw_rad);
  return {c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z()};
}

}  // namespace

double MoverBox::Distance(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d outside = (ToLocal(*this, p).cwiseAbs() - 0.5 * size).cwiseMax(0.0);
  return outside.norm();
}

bool MoverBox::RayHits(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                       double margin) const {
  const Eigen::Vector3d o = ToLocal(*this, origin);
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  const Eigen::Vector3d d(c * dir.x() + s * dir.y(), -s * dir.x() + c * dir.y(), dir.z());
  const Eigen::Vector3d half = 0.5 * size + Eigen::Vector3d::Constant(margin);
  double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-15) {
      if (std::abs(o[a]) > half[a]) return false;
      continue;
    }
    double ta = (-half[a] - o[a]) / d[a], tb = (half[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

std::string MoverOptions::Check() const {
  if (!(near_m >= 0.0) || !(static_clearance_m >= 0.0) || !(ray_margin_m >= 0.0)) {
    return "mover distances must be >= 0";
  }
  if (!(match_m > 0.0)) return "mover match distance must be > 0";
  if (!(samples_per_m2 > 0.0)) return "mover samples per m^2 must be > 0";
  return "";
}

std::vector<MoverBox> ReadMovers(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path.string(), "cannot open: " + ErrnoText(errno));
  std::vector<MoverBox> boxes;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    MoverBox b;
    long long t = 0;
    fields >> b.frame >> t >> b.id >> b.kind >> b.center.x() >> b.center.y() >> b.center.z() >>
        b.yaw_rad >> b.size.x() >> b.size.y() >> b.size.z();
    std::string extra;
    if (!fields || (fields >> extra) || !b.center.allFinite() || !std::isfinite(b.yaw_rad) ||
        !(b.size.minCoeff() >= 0.0)) {
      throw InputError(path.string() + ":" + std::to_string(number), "malformed mover line");
    }
    b.time_ns = t;
    boxes.push_back(std::move(b));
  }
  return boxes;
}

MoversReport MoverFigures(const std::vector<MoverBox>& all_boxes, std::size_t first_frame,
                          std::size_t last_frame, const TriangleMesh& mesh,
                          const std::vector<MapUpdate>& map, const TriangleMesh* static_surface,
                          const MoverOptions& options, const std::vector<PointId>* removed) {
  const TimestampNs start = MonotonicNowNs();
  MoversReport r;
  r.options = options;
  r.first_frame = first_frame;
  r.last_frame = last_frame;
  r.have_static = static_surface != nullptr;
  r.have_map = !map.empty();
  std::vector<MoverBox> boxes;
  std::set<int> ids;
  const std::size_t final_frame = last_frame - 1;
  for (const MoverBox& b : all_boxes) {
    if (b.frame < first_frame || b.frame >= last_frame) continue;
    boxes.push_back(b);
    ids.insert(b.id);
  }
  r.movers = ids.size();
  r.boxes = boxes.size();
  std::unordered_map<TimestampNs, std::vector<const MoverBox*>> at_time;
  for (const MoverBox& b : boxes) at_time[b.time_ns].push_back(&b);

  std::optional<TriangleDistance> static_distance;
  if (static_surface != nullptr) static_distance.emplace(*static_surface);
  auto off_static = [&](const Eigen::Vector3d& p) {
    return !static_distance || static_distance->Nearest(p, options.static_clearance_m).distance >
                                   options.static_clearance_m;
  };

  // Points: the first view shows a mover (its ray, beyond the point too,
  // since a mover's point triangulates at a wrong depth along it).
  if (r.have_map) {
    std::unordered_map<CameraId, const MapCamera*> cameras;
    for (const MapUpdate& u : map) {
      for (const MapCamera& c : u.cameras) cameras[c.id] = &c;
    }
    std::vector<Eigen::Vector3d> positions;
    std::vector<const MapPoint*> points;
    std::vector<const MoverBox*> on_mover;  // the first box met, null when none
    for (const MapUpdate& u : map) {
      for (const MapPoint& p : u.points) {
        if (p.seen_by.empty()) continue;
        const auto cam = cameras.find(p.seen_by.front());
        if (cam == cameras.end()) continue;
        const MoverBox* hit = nullptr;
        const auto it = at_time.find(cam->second->time_ns);
        if (it != at_time.end()) {
          const Eigen::Vector3d origin = cam->second->world_from_camera.translation();
          for (const MoverBox* b : it->second) {
            if (hit == nullptr &&
                b->RayHits(origin, p.point_in_world - origin, options.ray_margin_m)) {
              hit = b;
            }
          }
        }
        if (hit != nullptr && !off_static(p.point_in_world)) hit = nullptr;
        positions.push_back(p.point_in_world);
        points.push_back(&p);
        on_mover.push_back(hit);
        r.map_points_on_movers += hit != nullptr ? 1 : 0;
      }
    }
    r.map_points = positions.size();
    const PointDistance nearest(positions);
    std::vector<std::uint8_t> in_mesh(positions.size(), 0);
    for (const Eigen::Vector3d& v : mesh.vertices) {
      const NearestResult n = nearest.Nearest(v, options.match_m);
      if (n.distance <= options.match_m) in_mesh[n.index] = 1;
    }
    if (removed != nullptr) {
      r.have_removed = true;
      std::unordered_map<PointId, std::size_t> index;
      for (std::size_t i = 0; i < points.size(); ++i) index.emplace(points[i]->id, i);
      for (PointId id : *removed) {
        ++r.removed;
        const auto it = index.find(id);
        if (it == index.end()) {
          ++r.removed_unknown;
        } else if (on_mover[it->second] != nullptr) {
          ++r.removed_on_movers;
        }
      }
    }
    std::map<int, MoversReport::MoverCount> by_mover;
    for (std::size_t i = 0; i < positions.size(); ++i) {
      if (!in_mesh[i]) continue;
      ++r.mesh_points;
      if (on_mover[i] != nullptr) {
        ++r.mesh_points_on_movers;
        r.mesh_point_ids_on_movers.push_back(points[i]->id);
        MoversReport::MoverCount& count = by_mover[on_mover[i]->id];
        count.id = on_mover[i]->id;
        count.kind = on_mover[i]->kind;
        ++count.mesh_points;
      }
    }
    for (auto& [id, count] : by_mover) r.mesh_points_by_mover.push_back(std::move(count));
  }

  // Area: samples near a past box, off the static surface, not near a final box.
  if (!boxes.empty() && !mesh.triangles.empty()) {
    Eigen::AlignedBox3d reach;
    for (const MoverBox& b : boxes) {
      const double r_box = 0.5 * b.size.norm() + options.near_m;
      reach.extend(b.center - Eigen::Vector3d::Constant(r_box));
      reach.extend(b.center + Eigen::Vector3d::Constant(r_box));
    }
    std::vector<std::uint32_t> near_triangles;
    for (std::uint32_t i = 0; i < mesh.triangles.size(); ++i) {
      Eigen::AlignedBox3d tb;
      for (int k = 0; k < 3; ++k) tb.extend(mesh.vertices[mesh.triangles[i][k]]);
      if (reach.intersects(tb)) near_triangles.push_back(i);
    }
    if (!near_triangles.empty()) {
      const SurfaceSamples samples =
          SampleSurface(mesh, options.samples_per_m2, 20'000'000, 1, &near_triangles);
      for (const Eigen::Vector3d& p : samples.points) {
        bool near_past = false, near_end = false;
        for (const MoverBox& b : boxes) {
          if (b.Distance(p) > options.near_m) continue;
          (b.frame == final_frame ? near_end : near_past) = true;
        }
        if (!near_past && !near_end) continue;
        if (!off_static(p)) continue;
        if (near_end) {
          r.end_area_m2 += samples.area_per_sample_m2;
        } else {
          r.past_area_m2 += samples.area_per_sample_m2;
        }
      }
    }
  }
  r.seconds = NanosToSeconds(MonotonicNowNs() - start);
  return r;
}

std::vector<PointId> ReadRemovedPointIds(const std::filesystem::path& path,
                                         std::vector<Eigen::Vector3d>* positions) {
  std::ifstream in(path);
  if (!in) throw InputError(path.string(), "cannot open: " + ErrnoText(errno));
  std::vector<PointId> ids;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    long long update = 0;
    PointId id = 0;
    Eigen::Vector3d p;
    if (!(fields >> update >> id >> p.x() >> p.y() >> p.z()) || !p.allFinite()) {
      throw InputError(path.string() + ":" + std::to_string(number), "malformed removed point");
    }
    ids.push_back(id);
    if (positions != nullptr) positions->push_back(p);
  }
  return ids;
}

}  // namespace edgecarve::eval
