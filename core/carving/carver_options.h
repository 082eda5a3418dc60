// Tunables of the carving back-end (core/carving/carver.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace edgecarve {

struct CarverOptions {
  // Votes (Inverse Cone Heuristic, IROS 2015 section III.C), in units of one
  // traversal. Stored as integers in 1/1000 units, so they are rounded to
  // 0.001.
  double w1 = 1.0;                   // each cell a viewing ray traverses
  double w2 = 0.8;                   // its lateral neighbours (not entry/exit facet)
  double w3 = 0.2;                   // the neighbours of those (paper: w2 / 4)
  bool inverse_cone_enabled = true;  // false: traversed cells get w1 only
  double free_vote_threshold = 1.0;  // a cell is free space when vote >= this (votes)
  // A cell may join or leave O only when at least one ray traversed it.
  bool require_traversal = true;
  // The cone stops short of the ray's point: a traversed cell spreads only
  // when all its vertices are at least this far from it, which keeps the
  // spreading off the cells around the observed point (m; 0 = spread along
  // the whole ray). Matters only without require_traversal; on the KITTI
  // sample no stop distance kept the surface (docs/CARVING.md, "Cone stop").
  double cone_stop_m = 0.0;
  // A free cell the single-cell test refuses may join O together with at
  // most this many extra cells of its vertices' stars, chosen so that every
  // vertex stays regular (0 = never).
  std::size_t bridge_max_cells = 8;

  // The vehicle's own body is known free space, as a costmap clears the
  // robot's footprint: the cells meeting this box of every live camera
  // within body_refresh_m of the newest one are free whatever the rays say.
  // Box in the camera frame (x right, y down, z forward), metres: x_min,
  // x_max, y_min, y_max, z_min, z_max; empty = no body. Default: the KITTI
  // car seen from its camera 0 (1.65 m above the road): 1.8 m wide, from
  // camera height down to 0.25 m above the road, from 3 m behind the camera
  // to 1 m ahead of it.
  std::vector<double> body_box_m{-0.9, 0.9, 0.0, 1.4, -3.0, 1.0};
  double body_refresh_m = 30.0;  // cameras whose body is carved again each update (m)

  // Steiner points: a sparse set of grid points around the cameras, so every
  // ray stays inside the triangulation.
  double steiner_step_m = 10.0;    // grid spacing (m)
  double steiner_radius_m = 60.0;  // grid points within this distance of a camera (m)

  // Viewing rays longer than this are not used; a point with no usable ray
  // is rejected (m).
  double max_ray_length_m = 40.0;
  // Rays used per point: 0 = one per view; else this many views spread over
  // the point's track, both ends included (consecutive frames of a track are
  // centimetres to a metre apart and carve nearly the same cells). KITTI
  // sample end to end, 2 against 3: laser rays blocked 32.3 against 31.1 %,
  // worst frame 44 against 43 %, gt -> mesh 0.278 against 0.281 m, and 20 %
  // less back-end time (docs/CARVING.md, "Rays per point").
  std::size_t max_rays_per_point = 2;

  // Shrinking before insertion: region E = conflict zone D plus this many
  // vertex rings; each retry of a deferred point adds one ring, up to
  // max_shrink_rings.
  int shrink_rings = 1;
  int max_shrink_rings = 4;

  // Retirement of space far from the newest camera: cells whose vertices are
  // all farther than retire_distance_m are frozen into the sink and released.
  // Must exceed steiner_radius_m + steiner_step_m so no future ray reaches
  // them on a drive that does not come back.
  bool retirement_enabled = true;
  double retire_distance_m = 100.0;  // (m)
  double retire_bucket_m = 16.0;     // size of the vertex buckets scanned for retirement (m)
  // Removing retired vertices (CGAL's hole retriangulation) is spread over
  // updates: each update removes 1/retire_removal_spread of those waiting,
  // rounded up. A bucket row falling behind frees a few thousand vertices at
  // once, which took 200 ms in one update. The backlog drains geometrically,
  // so memory stays bounded (updates; 1 = all at once).
  int retire_removal_spread = 8;

  // Caps on the live triangulation: new points are rejected (and counted)
  // once it holds max_points points; no insertion, Steiner points included,
  // takes it beyond max_cells cells (infinite cells included).
  std::uint64_t max_points = 5'000'000;
  std::uint64_t max_cells = 40'000'000;

  // Mesh output: drop triangles with a Steiner vertex (then split vertices
  // whose remaining triangles form several fans, so the output stays manifold).
  bool exclude_steiner_triangles = true;

  // Critical-artifact counter: a component of traversed, non-O cells is
  // critical when one of its edges subtends more than this angle at a camera
  // centre within max_ray_length_m (degrees).
  double artifact_angle_deg = 5.0;

  // Moving points (Romanoni & Matteucci, ICIAP 2015; docs/MOVING_OBJECTS.md).
  // A point on a vehicle driving along the line of sight triangulates as a
  // consistent static point at a wrong depth. A point is removed with its
  // rays (O repaired locally) when it lies in the vehicle body box of a
  // later camera, or when later cameras saw past it: around its direction
  // (moving_pass_angle_deg) they have at least moving_min_rays rays, from
  // moving_min_cameras cameras, to points beyond it, surrounding it
  // (moving_max_gap_deg), and at most moving_max_level_rays ending at its
  // depth. A static surface, thin or not, is passed on its free side only
  // and shows its own points at its depth; a point it hides is not passed.
  // Off: measured, it removed few of the points on movers (the doc).
  bool moving_removal_enabled = false;
  std::size_t moving_min_rays = 3;     // later rays passing the point (>= 1)
  std::size_t moving_min_cameras = 2;  // distinct later cameras among them (>= 1)
  // A ray passes the point only when its own point lies beyond the vertex
  // by at least max(moving_min_beyond_m, moving_beyond_ratio x the vertex's
  // depth along the ray): closer targets may be the same surface (m, ratio).
  double moving_min_beyond_m = 0.5;
  double moving_beyond_ratio = 0.1;
  // A ray passes the point when it comes within this angle of it, seen from
  // the ray's camera (deg; about 6 px at KITTI's 721 px focal length).
  double moving_pass_angle_deg = 2.0;
  // The passing rays must surround the point: the largest angle between
  // their sides of it, around the viewing direction, at most this (deg).
  double moving_max_gap_deg = 150.0;
  // Later rays ending at the point's depth (within the margin above) within
  // the pass angle: a surface seen there, the point may be on it (rays).
  std::size_t moving_max_level_rays = 0;
  std::size_t moving_max_checks = 20000;  // points examined per update (budget)
  std::size_t moving_max_removals = 500;  // points removed per update (budget)

  bool HasBody() const { return !body_box_m.empty(); }

  // Empty when valid, else the reason.
  void Check() const;  // throws OptionError
};

}  // namespace edgecarve
