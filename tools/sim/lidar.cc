#include "tools/sim/lidar.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace edgecarve::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr std::uint32_t kLeafSize = 4;

// Slab test; branch-free min/max (zero direction components are replaced by
// tiny ones in SafeInverse, so no NaN arises).
inline bool RayBox(const Eigen::AlignedBox3d& box, const Eigen::Vector3d& origin,
                   const Eigen::Vector3d& inv_dir, double t_max, double* t_enter) {
  double t0 = 0.0, t1 = t_max;
  for (int a = 0; a < 3; ++a) {
    const double near = (box.min()[a] - origin[a]) * inv_dir[a];
    const double far = (box.max()[a] - origin[a]) * inv_dir[a];
    t0 = std::max(t0, std::min(near, far));
    t1 = std::min(t1, std::max(near, far));
  }
  *t_enter = t0;
  return t0 <= t1;
}

inline Eigen::Vector3d SafeInverse(const Eigen::Vector3d& d) {
  Eigen::Vector3d inv;
  for (int a = 0; a < 3; ++a) inv[a] = 1.0 / (d[a] == 0.0 ? 1e-300 : d[a]);
  return inv;
}

}  // namespace

void Bvh::Build(const SceneMesh& mesh) {
  nodes_.clear();
  tris_.clear();
  bounds_.setEmpty();
  std::vector<Eigen::Vector3d> centroids;
  for (std::uint32_t i = 0; i < mesh.triangles.size(); ++i) {
    const SceneTriangle& t = mesh.triangles[i];
    const Eigen::Vector3d& a = mesh.vertices[t.v[0]];
    const Eigen::Vector3d& b = mesh.vertices[t.v[1]];
    const Eigen::Vector3d& c = mesh.vertices[t.v[2]];
    tris_.push_back({a, b - a, c - a, i});
    centroids.push_back((a + b + c) / 3.0);
  }
  if (tris_.empty()) return;
  nodes_.reserve(2 * tris_.size() / kLeafSize + 2);
  BuildRange(0, static_cast<std::uint32_t>(tris_.size()), &centroids);
  bounds_ = nodes_[0].box;
}

std::uint32_t Bvh::BuildRange(std::uint32_t begin, std::uint32_t end,
                              std::vector<Eigen::Vector3d>* centroids) {
  const auto index = static_cast<std::uint32_t>(nodes_.size());
  nodes_.emplace_back();
  Eigen::AlignedBox3d box, centre_box;
  for (std::uint32_t i = begin; i < end; ++i) {
    const Tri& t = tris_[i];
    box.extend(t.v0);
    box.extend(Eigen::Vector3d(t.v0 + t.e1));
    box.extend(Eigen::Vector3d(t.v0 + t.e2));
    centre_box.extend((*centroids)[i]);
  }
  nodes_[index].box = box;
  if (end - begin <= kLeafSize) {
    nodes_[index].first = begin;
    nodes_[index].count = end - begin;
    return index;
  }
  int axis = 0;
  centre_box.sizes().maxCoeff(&axis);
  const std::uint32_t mid = begin + (end - begin) / 2;
  // Sort a permutation, then apply it to both arrays (nth_element on pairs
  // keeps triangles and centroids together).
  std::vector<std::uint32_t> order(end - begin);
  std::iota(order.begin(), order.end(), begin);
  std::nth_element(order.begin(), order.begin() + (mid - begin), order.end(),
                   [&](std::uint32_t a, std::uint32_t b) {
                     const double ca = (*centroids)[a][axis], cb = (*centroids)[b][axis];
                     return ca < cb || (ca == cb && a < b);
                   });
  std::vector<Tri> tris(order.size());
  std::vector<Eigen::Vector3d> cents(order.size());
  for (std::size_t i = 0; i < order.size(); ++i) {
    tris[i] = tris_[order[i]];
    cents[i] = (*centroids)[order[i]];
  }
  std::copy(tris.begin(), tris.end(), tris_.begin() + begin);
  std::copy(cents.begin(), cents.end(), centroids->begin() + begin);
  const std::uint32_t left = BuildRange(begin, mid, centroids);
  const std::uint32_t right = BuildRange(mid, end, centroids);
  nodes_[index].first = left;
  nodes_[index].second = right;
  nodes_[index].count = 0;
  return index;
}

bool Bvh::Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_max,
                    double* t_hit, std::uint32_t* triangle) const {
  if (nodes_.empty()) return false;
  const Eigen::Vector3d inv_dir = SafeInverse(direction);
  double best = t_max;
  bool found = false;
  // Stack of (node, entry distance); the nearer child is visited first so
  // that `best` shrinks early and prunes the farther one.
  std::uint32_t stack[64];
  double stack_t[64];
  int top = 0;
  double root_t = 0.0;
  if (!RayBox(nodes_[0].box, origin, inv_dir, best, &root_t)) return false;
  stack[top] = 0;
  stack_t[top++] = root_t;
  while (top > 0) {
    --top;
    if (stack_t[top] > best) continue;
    const Node& node = nodes_[stack[top]];
    if (node.count > 0) {
      for (std::uint32_t i = node.first; i < node.first + node.count; ++i) {
        // Moeller-Trumbore.
        const Tri& tri = tris_[i];
        const Eigen::Vector3d p = direction.cross(tri.e2);
        const double det = tri.e1.dot(p);
        if (std::abs(det) < 1e-14) continue;
        const double inv_det = 1.0 / det;
        const Eigen::Vector3d s = origin - tri.v0;
        const double u = s.dot(p) * inv_det;
        if (u < 0.0 || u > 1.0) continue;
        const Eigen::Vector3d q = s.cross(tri.e1);
        const double v = direction.dot(q) * inv_det;
        if (v < 0.0 || u + v > 1.0) continue;
        const double t = tri.e2.dot(q) * inv_det;
        if (t > 1e-6 && t < best) {
          best = t;
          *triangle = tri.index;
          found = true;
        }
      }
      continue;
    }
    double t_first = 0.0, t_second = 0.0;
    const bool hit_first = RayBox(nodes_[node.first].box, origin, inv_dir, best, &t_first);
    const bool hit_second = RayBox(nodes_[node.second].box, origin, inv_dir, best, &t_second);
    if (top + 2 > 64) continue;  // depth is ~log2(n / 4); never reached in practice
    if (hit_first && hit_second) {
      const bool first_near = t_first <= t_second;
      stack[top] = first_near ? node.second : node.first;
      stack_t[top++] = first_near ? t_second : t_first;
      stack[top] = first_near ? node.first : node.second;
      stack_t[top++] = first_near ? t_first : t_second;
    } else if (hit_first) {
      stack[top] = node.first;
      stack_t[top++] = t_first;
    } else if (hit_second) {
      stack[top] = node.second;
      stack_t[top++] = t_second;
    }
  }
  if (found) *t_hit = best;
  return found;
}

const std::array<double, 64>& LidarElevationsDeg() {
  static const std::array<double, 64> elevations = [] {
    std::array<double, 64> e{};
    // Upper block: +2 to -8.33 in 1/3 degree steps; lower block: -8.83 to -24.8.
    for (int i = 0; i < 32; ++i) e[i] = 2.0 - i / 3.0;
    for (int i = 0; i < 32; ++i) e[32 + i] = -8.83 - i * (24.8 - 8.83) / 31.0;
    return e;
  }();
  return elevations;
}

void ScanLidar(const LidarOptions& options, const std::vector<LidarTarget>& targets,
               const Rigid3d& world_from_velodyne, std::vector<LidarPoint>* points) {
  points->clear();
  const auto& elevations = LidarElevationsDeg();
  std::array<double, 64> cos_e{}, sin_e{};
  for (int b = 0; b < 64; ++b) {
    cos_e[b] = std::cos(elevations[b] * kPi / 180.0);
    sin_e[b] = std::sin(elevations[b] * kPi / 180.0);
  }
  const Eigen::Vector3d origin = world_from_velodyne.translation();
  const Eigen::Matrix3d rotation = world_from_velodyne.linear();
  // Nearest meshes first: most rays end on the ground or a facade nearby,
  // and the shortened range then rejects the far tiles by their box.
  std::vector<std::pair<double, const LidarTarget*>> by_distance;
  for (const LidarTarget& target : targets) {
    const Eigen::AlignedBox3d& box = target.bvh->Bounds();
    if (box.isEmpty()) continue;
    const double distance = box.exteriorDistance(origin);
    if (distance <= options.max_range_m) by_distance.emplace_back(distance, &target);
  }
  std::stable_sort(by_distance.begin(), by_distance.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<const LidarTarget*> near_targets;
  for (const auto& entry : by_distance) near_targets.push_back(entry.second);
  for (int a = 0; a < options.azimuth_steps; ++a) {
    // Clockwise seen from above, starting behind the vehicle, as the HDL-64E spins.
    const double azimuth = kPi - 2.0 * kPi * a / options.azimuth_steps;
    const double ca = std::cos(azimuth), sa = std::sin(azimuth);
    for (int b = 0; b < 64; ++b) {
      const Eigen::Vector3d dir_velo(cos_e[b] * ca, cos_e[b] * sa, sin_e[b]);
      const Eigen::Vector3d dir = rotation * dir_velo;
      const Eigen::Vector3d inv = SafeInverse(dir);
      double best = options.max_range_m;
      const LidarTarget* hit_target = nullptr;
      std::uint32_t hit_triangle = 0;
      for (const LidarTarget* target : near_targets) {
        double enter = 0.0;
        if (!RayBox(target->bvh->Bounds(), origin, inv, best, &enter)) continue;
        double t = 0.0;
        std::uint32_t tri = 0;
        if (target->bvh->Intersect(origin, dir, best, &t, &tri)) {
          best = t;
          hit_target = target;
          hit_triangle = tri;
        }
      }
      if (hit_target == nullptr || best < options.min_range_m) continue;
      const SceneTriangle& tri = hit_target->mesh->triangles[hit_triangle];
      const Eigen::Vector3d& v0 = hit_target->mesh->vertices[tri.v[0]];
      const Eigen::Vector3d normal = (hit_target->mesh->vertices[tri.v[1]] - v0)
                                         .cross(hit_target->mesh->vertices[tri.v[2]] - v0)
                                         .normalized();
      const double incidence = std::abs(normal.dot(dir));
      LidarPoint point;
      point.point_in_velodyne = (best * dir_velo).cast<float>();
      point.reflectance = static_cast<float>(std::clamp(
          hit_target->mesh->materials[tri.material].reflectance * (0.3 + 0.7 * incidence), 0.0,
          1.0));
      points->push_back(point);
    }
  }
}

}  // namespace edgecarve::sim
