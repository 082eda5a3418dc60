// Helpers shared by the carving tests.
#pragma once

#include <array>
#include <map>
#include <vector>

#include "core/carving/carver.h"
#include "core/mesh/triangle_mesh.h"
#include "tools/synthetic_drive/synthetic_drive.h"

namespace edgecarve::testing {

// A carver scaled down for scenes of a few tens of metres: rays up to 15 m,
// Steiner grid every 5 m out to 20 m, retirement from 30 m in 8 m buckets.
inline CarverOptions SmallCarverOptions() {
  CarverOptions o;
  o.max_ray_length_m = 15.0;
  o.steiner_step_m = 5.0;
  o.steiner_radius_m = 20.0;
  o.retire_distance_m = 30.0;
  o.retire_bucket_m = 8.0;
  return o;
}

// The synthetic street at the scale of SmallCarverOptions: 120 points per
// keyframe seen from 3-6 cameras within 14 m, a 10 m wide street between
// 6 m facades, 10 m/s at 10 Hz.
inline SyntheticDriveOptions SmallDrive() {
  SyntheticDriveOptions d;
  d.points_per_keyframe = 120;
  d.max_range_m = 14.0;
  d.min_views = 3;
  d.max_views = 6;
  d.street_half_width_m = 5.0;
  d.facade_height_m = 6.0;
  d.speed_mps = 10.0;
  d.keyframe_rate_hz = 10.0;
  return d;
}

// Concatenates meshes, merging vertices with identical coordinates (every
// vertex of the carver is a distinct triangulation vertex, so equal
// coordinates mean the same vertex).
inline TriangleMesh MergeMeshes(const std::vector<const TriangleMesh*>& parts) {
  TriangleMesh out;
  std::map<std::array<double, 3>, std::uint32_t> index;
  for (const TriangleMesh* part : parts) {
    std::vector<std::uint32_t> remap(part->vertices.size());
    for (std::size_t v = 0; v < part->vertices.size(); ++v) {
      const auto& p = part->vertices[v];
      const std::array<double, 3> key{p.x(), p.y(), p.z()};
      const auto [it, fresh] = index.emplace(key, static_cast<std::uint32_t>(out.vertices.size()));
      if (fresh) out.vertices.push_back(p);
      remap[v] = it->second;
    }
    for (const auto& t : part->triangles) {
      out.triangles.push_back({remap[t[0]], remap[t[1]], remap[t[2]]});
    }
  }
  return out;
}

}  // namespace edgecarve::testing
