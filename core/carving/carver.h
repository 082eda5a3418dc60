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

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/carving/carver_options.h"
#include "core/common/map_input.h"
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

// One Update(): stage times (ns) and counts.
struct CarverStats {
  std::int64_t insert_ns = 0;  // Steiner + point location, conflict zones, insertion
  std::int64_t shrink_ns = 0;  // shrinking O before insertion
  std::int64_t trace_ns = 0;   // untrace, insertion-affected retrace, new rays
  std::int64_t grow_ns = 0;    // growing O (incl. incremental boundary upkeep)
  std::int64_t retire_ns = 0;  // retirement, sink output, vertex removal
  std::int64_t total_ns = 0;

  std::uint64_t points_received = 0;
  std::uint64_t points_inserted = 0;
  std::uint64_t points_deferred = 0;     // conflict zone still in O after shrinking
  std::uint64_t points_retried = 0;      // earlier deferred points tried again
  std::uint64_t rejected_cap = 0;        // max_points / max_cells reached
  std::uint64_t rejected_locked = 0;     // conflict zone touches retired space
  std::uint64_t rejected_no_rays = 0;    // no camera within max_ray_length_m (or unknown)
  std::uint64_t rejected_duplicate = 0;  // same position as an existing vertex
  std::uint64_t rejected_outside = 0;    // outside the Steiner hull
  std::uint64_t deferred_dropped = 0;    // deferred points abandoned when retired
  std::uint64_t steiner_inserted = 0;
  std::uint64_t steiner_blocked =
      0;  // conflict zone reaches emitted surface, or cell cap: retried later
  std::uint64_t rays_traced = 0;    // new rays
  std::uint64_t rays_retraced = 0;  // rays re-walked after their cells changed
  std::uint64_t rays_untraced = 0;
  std::uint64_t cells_traversed = 0;  // by all walks of this update
  std::uint64_t walk_failures = 0;
  std::uint64_t group_attempts = 0;  // several-at-once steps tried (grow and shrink)
  std::uint64_t group_successes = 0;
  // Of group_attempts: skipped because an earlier attempt at the same vertex
  // failed and nothing it depends on changed since (same outcome).
  std::uint64_t group_skipped = 0;
  // Cells the single-cell test refused that joined (or left) O together
  // with a few cells of their vertices' stars (CarverOptions::bridge_max_cells).
  std::uint64_t bridged_changes = 0;
  std::uint64_t bridge_cells = 0;  // the extra cells those changes moved
  std::uint64_t body_cells = 0;    // cells newly found inside a vehicle body box
  std::uint64_t cells_added_to_o = 0;
  std::uint64_t cells_removed_from_o = 0;
  std::uint64_t cells_retired = 0;
  std::uint64_t vertices_removed = 0;
  std::uint64_t triangles_emitted = 0;  // to the sink

  // State after the update.
  std::uint64_t cells = 0;
  std::uint64_t vertices = 0;
  std::uint64_t o_cells = 0;
  std::uint64_t surface_triangles = 0;  // live boundary facets (incl. Steiner ones)
  std::uint64_t live_rays = 0;
  std::uint64_t pending_points = 0;             // deferred, waiting for a retry
  std::uint64_t vertices_awaiting_removal = 0;  // retired (retire_removal_spread)
  // Live cameras whose centre's cell is not in O: each one is a camera
  // enclosed by surface, so this is 0 after every update when all holds.
  std::uint64_t cameras_outside_o = 0;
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

  const CarverOptions& Options() const;
  CarverStats Totals() const;  // counts summed over all updates, state now

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace edgecarve
