// Incremental Delaunay space carving into a 2-manifold surface (Romanoni &
// Matteucci, IROS 2015, on Litvinov & Lhuillier's incremental manifold).
//
// Per keyframe Update() inserts the new points into a 3D Delaunay
// triangulation (CGAL, kept out of this header), walks every new viewing ray
// from its camera to its point, accumulates free-space votes (Inverse Cone
// Heuristic) and grows the outside set O of carved cells while its boundary
// stays a 2-manifold (a cell the single-cell test refuses may join with a
// few more that keep every vertex regular; the vehicle's body around each
// camera is known free space). After every update each live camera centre
// lies in O. Points whose conflict zone touches O are first made
// insertable by shrinking O locally, else deferred and retried. Space far
// from the newest camera is retired: its surface goes to a
// RetiredSurfaceSink once, its cells, points and rays are released.
//
// Threads: a Carver is used by one thread at a time (no internal locking),
// const methods included: they write scratch state and memos in the cells
// and vertices.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/carving/carver_options.h"
#include "core/common/map_input.h"
#include "core/common/stats_fields.h"
#include "core/mesh/triangle_mesh.h"

namespace edgecarve {

// Receives frozen surface. Every facet of the carved boundary reaches the
// sink at most once and never appears in a later live mesh, so the chunks
// plus the live mesh are together the whole surface.
class RetiredSurfaceSink {
 public:
  virtual ~RetiredSurfaceSink() = default;
  virtual void Append(const TriangleMesh& frozen_chunk) = 0;
};

// Keeps every chunk in memory (tests, short runs).
class InMemorySurfaceSink : public RetiredSurfaceSink {
 public:
  void Append(const TriangleMesh& frozen_chunk) override { chunks_.push_back(frozen_chunk); }
  const std::vector<TriangleMesh>& chunks() const { return chunks_; }
  std::uint64_t triangle_count() const;

 private:
  std::vector<TriangleMesh> chunks_;
};

// One Update(): stage times (ns) and counts, then the state after it
// (kState: Carver::Totals() sums the rest over all updates and reports the
// state now). Listed once (core/common/stats_fields.h).
#define EDGECARVE_CARVER_STATS_FIELDS(X)                                                       \
  X(std::int64_t, insert_ns, kSum, "Steiner + point location, conflict zones, insertion")      \
  X(std::int64_t, shrink_ns, kSum, "shrinking O before insertion")                             \
  X(std::int64_t, trace_ns, kSum, "untrace, insertion-affected retrace, new rays")             \
  X(std::int64_t, grow_ns, kSum, "growing O (incl. incremental boundary upkeep)")              \
  X(std::int64_t, retire_ns, kSum, "retirement, sink output, vertex removal")                  \
  X(std::int64_t, moving_ns, kSum, "moving points: detection, shrink, removal, retrace")       \
  X(std::int64_t, total_ns, kSum, "the whole update")                                          \
  X(std::uint64_t, points_received, kSum, "points in the update")                              \
  X(std::uint64_t, points_inserted, kSum, "points that became vertices")                       \
  X(std::uint64_t, points_deferred, kSum, "conflict zone still in O after shrinking")          \
  X(std::uint64_t, points_retried, kSum, "earlier deferred points tried again")                \
  X(std::uint64_t, rejected_cap, kSum, "max_points / max_cells reached")                       \
  X(std::uint64_t, rejected_locked, kSum, "conflict zone touches retired space")               \
  X(std::uint64_t, rejected_no_rays, kSum, "no camera within max_ray_length_m (or unknown)")   \
  X(std::uint64_t, rejected_duplicate, kSum, "same position as an existing vertex")            \
  X(std::uint64_t, rejected_outside, kSum, "outside the Steiner hull")                         \
  X(std::uint64_t, deferred_dropped, kSum, "deferred points abandoned when retired")           \
  X(std::uint64_t, steiner_inserted, kSum, "Steiner grid points inserted")                     \
  X(std::uint64_t, steiner_blocked, kSum,                                                      \
    "conflict zone reaches emitted surface, or cell cap: retried later")                       \
  X(std::uint64_t, rays_traced, kSum, "new rays")                                              \
  X(std::uint64_t, rays_retraced, kSum, "rays re-walked after their cells changed")            \
  X(std::uint64_t, rays_untraced, kSum, "rays whose counts were taken out")                    \
  X(std::uint64_t, cells_traversed, kSum, "by all walks of this update")                       \
  X(std::uint64_t, walk_failures, kSum, "walks that did not reach their point (a bug)")        \
  X(std::uint64_t, group_attempts, kSum, "several-at-once steps tried (grow and shrink)")      \
  X(std::uint64_t, group_successes, kSum, "several-at-once steps kept")                        \
  X(std::uint64_t, group_skipped, kSum,                                                        \
    "of group_attempts: an earlier attempt at the same vertex failed and nothing it depends "  \
    "on changed since (same outcome)")                                                         \
  X(std::uint64_t, bridged_changes, kSum,                                                      \
    "cells the single-cell test refused that joined (or left) O together with a few cells of " \
    "their vertices' stars (CarverOptions::bridge_max_cells)")                                 \
  X(std::uint64_t, body_cells, kSum, "cells newly found inside a vehicle body box")            \
  X(std::uint64_t, bridge_cells, kSum, "the extra cells bridged changes moved")                \
  X(std::uint64_t, cells_added_to_o, kSum, "cells that joined O")                              \
  X(std::uint64_t, cells_removed_from_o, kSum, "cells that left O")                            \
  X(std::uint64_t, cells_retired, kSum, "cells frozen by retirement")                          \
  X(std::uint64_t, vertices_removed, kSum, "retired vertices removed")                         \
  X(std::uint64_t, triangles_emitted, kSum, "to the sink")                                     \
  X(std::uint64_t, moving_checked, kSum,                                                       \
    "moving points (CarverOptions::moving_*): vertices examined in detail")                    \
  X(std::uint64_t, points_removed_moving, kSum, "vertices removed as moving, with their rays") \
  X(std::uint64_t, moving_deferred, kSum,                                                      \
    "found moving but kept this update: O could not be shrunk off their cells (examined "      \
    "again when crossed again)")                                                               \
  X(std::uint64_t, moving_in_body, kSum, "of the removed: inside a later camera's body box")   \
  X(std::uint64_t, cells, kState, "live cells")                                                \
  X(std::uint64_t, vertices, kState, "live vertices")                                          \
  X(std::uint64_t, o_cells, kState, "live cells in O")                                         \
  X(std::uint64_t, surface_triangles, kState, "live boundary facets (incl. Steiner ones)")     \
  X(std::uint64_t, live_rays, kState, "rays of live points")                                   \
  X(std::uint64_t, pending_points, kState, "deferred, waiting for a retry")                    \
  X(std::uint64_t, vertices_awaiting_removal, kState, "retired (retire_removal_spread)")       \
  X(std::uint64_t, cameras_outside_o, kState,                                                  \
    "live cameras whose centre's cell is not in O: each one is a camera enclosed by surface, " \
    "so this is 0 after every update when all holds")

struct CarverStats {
  EDGECARVE_CARVER_STATS_FIELDS(EDGECARVE_STATS_MEMBER)
};

// A point the last Update removed as moving (CarverOptions::moving_*).
struct RemovedPoint {
  PointId id = 0;
  Eigen::Vector3d point_in_world = Eigen::Vector3d::Zero();
};

class Carver {
 public:
  explicit Carver(const CarverOptions& options, RetiredSurfaceSink* sink = nullptr);
  ~Carver();
  Carver(const Carver&) = delete;
  Carver& operator=(const Carver&) = delete;

  // Throws InputError for malformed input (non-finite values, a camera id
  // sent twice); points naming unknown cameras lose those rays.
  CarverStats Update(const MapUpdate& update);

  // The live surface (not yet retired), oriented toward free space. Cost
  // proportional to the surface, not the triangulation.
  void ExtractLiveMesh(TriangleMesh* mesh) const;
  // The input that is still live, as one update: every point that is
  // inserted and not retired, or deferred, with the cameras of its rays,
  // including rays deleted with cameras far behind (the carver keeps those
  // cameras' poses while live points name them), and those cameras (ids
  // ascending). A new Carver given it carves the same live region again from
  // the same points and rays, so a restarted daemon goes on with the map
  // instead of beginning a second surface on top of it (docs/DAEMON.md,
  // "Resume rules"). Points without any ray are left out and counted in
  // `without_rays`. O(live points + rays).
  MapUpdate LiveInput(std::uint64_t* without_rays = nullptr) const;
  // LiveInput() as the sequence of updates the front-end would have sent:
  // one per camera in id order, with the points whose newest camera it is.
  // Carving it update by update grows O in the order the first carver did;
  // one update of everything grows it over the final triangulation, where
  // the manifold test refuses cells the incremental order had carved
  // (measured on a generated drive: matter left in the driven corridor).
  static std::vector<MapUpdate> InCameraOrder(MapUpdate input, std::size_t cameras_per_update = 1);
  // Diagnostic (O(triangulation)): the boundary of every cell that is in O
  // or could join it by the vote rule, manifold or not: the surface O would
  // have without the manifold constraint.
  void ExtractFreeSpaceBoundary(TriangleMesh* mesh) const;

  // Freezes everything still live into the sink (end of a drive).
  void RetireAll();

  // Connected components of traversed, non-O live cells containing an edge
  // seen under more than options.artifact_angle_deg from a live camera
  // (Litvinov & Lhuillier's critical artifacts). Scans the triangulation:
  // an evaluation tool, not for the per-keyframe path.
  std::uint64_t CountCriticalArtifacts() const;

  // Brute-force self check (O(triangulation)): CGAL validity, every vote and
  // traversal count recomputed from all live rays, boundary facet set,
  // locking rules. Empty when all hold, else a description.
  std::string CheckInvariants() const;

  // The points the last Update removed as moving, in removal order.
  const std::vector<RemovedPoint>& RemovedAsMoving() const;

  const CarverOptions& Options() const;
  CarverStats Totals() const;  // counts summed over all updates, state now

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace edgecarve
