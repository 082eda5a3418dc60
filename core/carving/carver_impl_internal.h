// State and stages of Carver (core/carving/carver.h). Internal.
//
// Vote invariant kept exactly at the end of every stage: each finite cell's
// vote and traversal count equal the sum of the contributions of the live
// (traced) rays walked in the current triangulation. A ray's contributions
// reach at most two facet steps from its traversed cells, so the rays
// affected by destroying cells (insertion, vertex removal) are those indexed
// (cell -> ray list) in the 2-ring of the destroyed cells. The new cells fill
// exactly the region of the destroyed ones, so outside it an affected ray
// crosses the same cells as before: only the stretch of its path from its
// first to its last step touching a destroyed cell is subtracted before the
// change and walked again after it (the local retrace, carver_votes.cc).
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <deque>
#include <iosfwd>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <vector>

#include "core/carving/address_index_internal.h"
#include "core/carving/carver.h"
#include "core/carving/carver_types_internal.h"
#include "core/carving/manifold_tests_internal.h"
#include "core/carving/ray_walk_internal.h"

namespace edgecarve {

// Types of the carver's state, internal to the carving library: they live in
// carving_internal so that no other library's same-named type can clash with
// them (one definition rule; the EDGECARVE_ODR_CHECK build verifies it). The
// using-declarations below serve the carving .cc files only.
namespace carving_internal {

// Slot for a new record in a record vector with a free list (cameras,
// points, rays): a freed slot is reused before the vector grows, so slots stay
// dense and a record's slot is stable for its lifetime. The record is left as
// it was: cameras and points are reset by the caller, rays keep their
// generation and incarnation counters across reuse.
template <class Record>
std::uint32_t TakeSlot(std::vector<Record>* records, std::vector<std::uint32_t>* free_slots) {
  if (!free_slots->empty()) {
    const std::uint32_t slot = free_slots->back();
    free_slots->pop_back();
    return slot;
  }
  records->emplace_back();
  return static_cast<std::uint32_t>(records->size() - 1);
}

// What the self check (carver_check.cc) expects of one cell, recomputed from
// every traced ray with the votes spread explicitly as the paper states them.
struct ExpectedCellCounts {
  std::int64_t vote = 0;
  std::uint32_t traversals = 0;
  std::uint32_t lateral[4] = {0, 0, 0, 0};
};
using ExpectedCounts = std::unordered_map<std::uint64_t, ExpectedCellCounts>;  // by cell id

// A cell's ray-list entry: ray slot (32 bits), the walk's entry and exit
// facet in that cell (3 bits each, +1, 0 = none), ray generation (26 bits).
inline constexpr int kEntryCodeShift = 26;
inline constexpr std::uint64_t kEntryGenerationMask = (std::uint64_t{1} << kEntryCodeShift) - 1;
inline std::uint64_t EntryStepCode(int entry, int exit) {
  return static_cast<std::uint64_t>(((entry + 1) << 3) | (exit + 1)) << kEntryCodeShift;
}

struct CameraRecord {
  CameraId id = 0;
  TimestampNs time_ns = 0;
  Point center{0.0, 0.0, 0.0};
  std::vector<std::uint64_t> rays;  // (ray slot << 32 | incarnation); stale entries skipped
  Eigen::Matrix3d world_from_camera_rotation = Eigen::Matrix3d::Identity();
  Cell cached_cell;
  std::uint64_t cache_epoch = 0;  // cached_cell valid while equal to Impl::epoch_
  bool alive = false;
};

enum class PointState : std::uint8_t { kFree, kPending, kInserted };

struct PointRecord {
  PointId id = 0;
  Point position{0.0, 0.0, 0.0};
  float mean_reprojection_error_px = 0.0F;  // as received (LiveInput)
  // Cameras whose rays to it were deleted with them (far behind): LiveInput
  // still lists them, so a carver that takes the live input over carves the
  // space those rays had carved.
  std::vector<CameraId> released;
  Vertex vertex;
  std::vector<CameraId> cameras;  // rays to create at insertion (ids: slots get reused)
  std::vector<std::uint32_t> rays;
  std::uint32_t attempts = 0;  // deferrals so far
  PointState state = PointState::kFree;
};

enum class RayState : std::uint8_t { kFree, kIdle, kTraced };

struct RayRecord {
  std::uint32_t camera = 0;
  std::uint32_t point = 0;
  std::uint32_t generation = 0;   // bumped at every untrace: stales cell ray-list entries
  std::uint32_t incarnation = 0;  // bumped at every reuse of the slot
  std::uint32_t group_stamp = 0;  // UntraceAround: group_head valid while equal to its stamp
  std::uint32_t group_head = 0;
  RayState state = RayState::kFree;
};

// One run of consecutive changed steps of an affected ray, walked again
// after the change: from the resume point to `stop`, the first unchanged
// step after the run.
struct LocalRetrace {
  enum class Resume : std::uint8_t {
    kAtCamera,      // the camera cell changed: walk from the relocated camera
    kInCell,        // from resume_cell (unchanged), entered by resume_facet
    kThroughFacet,  // from the cell beyond resume_cell's facet resume_facet
  };
  std::uint32_t ray = 0;
  Resume resume = Resume::kAtCamera;
  Cell resume_cell;
  int resume_facet = -1;
  Cell stop;  // null: the run reaches the ray's point
  int stop_entry = -1;
};

// A step of a live ray on a cell whose contributions reach destroyed cells.
struct RayTouch {
  std::uint32_t ray = 0;
  Cell cell;
  int entry = -1;
  int exit = -1;
};

struct AffectedRays {
  std::vector<std::uint32_t> full;  // untraced entirely, retraced from the camera
  std::vector<LocalRetrace> local;
};

// A point or Steiner point waiting for insertion in this update.
struct Candidate {
  Point position{0.0, 0.0, 0.0};
  std::uint32_t point_slot = kNoSlot;  // kNoSlot: Steiner
  std::uint64_t steiner_key = 0;
  std::vector<Cell> conflict;  // D in the pre-insertion triangulation
  bool needs_shrink = false;
  bool insertable = false;
};

}  // namespace carving_internal

using carving_internal::AffectedRays;
using carving_internal::CameraRecord;
using carving_internal::Candidate;
using carving_internal::Cell;
using carving_internal::Dt;
using carving_internal::EntryStepCode;
using carving_internal::ExpectedCounts;
using carving_internal::kEntryCodeShift;
using carving_internal::kEntryGenerationMask;
using carving_internal::LocalRetrace;
using carving_internal::Point;
using carving_internal::PointRecord;
using carving_internal::PointState;
using carving_internal::RayRecord;
using carving_internal::RayState;
using carving_internal::RayTouch;
using carving_internal::TakeSlot;
using carving_internal::Vertex;

class Carver::Impl {
 public:
  Impl(const CarverOptions& options, RetiredSurfaceSink* sink);

  CarverStats Update(const MapUpdate& update);
  void ExtractLiveMesh(TriangleMesh* mesh) const;
  MapUpdate LiveInput(std::uint64_t* without_rays) const;
  void ExtractFreeSpaceBoundary(TriangleMesh* mesh) const;
  std::uint64_t CountCamerasOutsideO();
  void RetireAll();
  std::uint64_t CountCriticalArtifacts() const;
  std::string CheckInvariants() const;

  const CarverOptions& Options() const { return options_; }
  const std::vector<RemovedPoint>& RemovedAsMoving() const { return removed_as_moving_; }
  CarverStats Totals() const;

 private:
  // carver_check.cc: the steps of CheckInvariants; each appends what fails.
  ExpectedCounts RecomputeRayCounts(std::ostringstream* problems) const;
  // Returns the boundary facets of O (cell id * 4 + facet) found by the scan.
  std::unordered_set<std::uint64_t> CheckCells(const ExpectedCounts& expected,
                                               std::ostringstream* problems) const;
  void CheckLockRule(std::ostringstream* problems) const;
  void CheckVertexCaches(std::ostringstream* problems) const;
  void CheckBoundaryList(const std::unordered_set<std::uint64_t>& boundary,
                         std::ostringstream* problems) const;

  // carver.cc: input, Steiner grid, insertion pipeline.
  void AddCamera(const MapCamera& camera, std::vector<Candidate>* candidates);
  void AddPoint(const MapPoint& point, std::vector<Candidate>* candidates);
  void BootstrapInsert(std::vector<Candidate>* candidates);
  // Removes a vertex just inserted (before any ray or O cell uses its
  // star); returns one of the cells filling its place.
  Cell UndoInsertion(Vertex v);
  void RefuseForCellCap(const Candidate& candidate);
  void InsertBatch(std::vector<Candidate>* candidates);
  // The steps of InsertBatch.
  bool LocateConflictZones(std::vector<Candidate>* candidates, Cell* hint);
  void ShrinkConflictRegions(const std::vector<Candidate>& candidates);
  std::vector<Cell> DeferCandidatesInO(std::vector<Candidate>* candidates);
  void ForgetShrunkCells(const std::vector<Cell>& destroyed);
  std::vector<std::uint32_t> InsertCandidates(std::vector<Candidate>* candidates, Cell hint);
  void FinishInsertedVertex(Vertex v, const Candidate& candidate);
  void AssignIdsAround(Vertex v, std::uint8_t extra_flags);
  void RejectPoint(std::uint32_t slot);
  void FreePoint(std::uint32_t slot);
  std::uint32_t NewStamp() { return ++stamp_; }
  std::uint64_t FiniteCellCount() const;
  // The "state after the update" fields of CarverStats.
  void FillState(CarverStats* s) const;

  // carver_votes.cc: walks and votes.
  Cell CameraCell(CameraRecord& camera, Cell hint);
  // The ray's full walk from its camera's (cached) cell to its point.
  bool WalkFromCamera(const RayRecord& ray, std::vector<carving_internal::WalkStep>* path);
  bool TraceRay(std::uint32_t ray_slot);
  void TraceRays(const std::vector<std::uint32_t>& rays, std::uint64_t* traced);
  void UntraceRay(std::uint32_t ray_slot);
  // Adds (sign +1) or subtracts (-1) the ray's counts along `path`.
  void ApplyPath(const std::vector<carving_internal::WalkStep>& path, int sign,
                 std::uint32_t ray_slot, std::uint64_t ray_entry);
  // Whether the ray's step in `cell` spreads across its lateral facets: a
  // middle step (neither the camera's nor the point's cell) of a cell whose
  // vertices all keep cone_stop_m from the ray's point. Depends only on the
  // cell's vertices and the point, so tracing and untracing agree.
  bool Spreads(const carving_internal::WalkStep& step, const Point& ray_point) const;
  // The cell's vote: w1 per traversal plus the Inverse Cone spreading of the
  // rays crossing its neighbours, from the counts of its 2-ring. The
  // straightforward 2-ring sum: the reference the self check compares the
  // fast form against.
  std::int64_t Vote(Cell cell) const;
  // The same value from the neighbours' inflows: sum over x's finite
  // neighbours n of w2 * (n's lateral count toward x) + w3 * (Inflow(n) -
  // x's lateral count toward n). With `memo` the inflows are memoised for
  // the pass (neighbouring cells share them), without it nothing is written.
  std::int64_t VoteFromInflow(Cell cell, bool memo) const;
  // Sum of the lateral counts of n's finite neighbours across their facet
  // toward n (what they spread into n).
  std::uint64_t Inflow(Cell n) const;
  std::int64_t CachedVote(Cell cell) const;  // Vote() memoised for the current pass
  void MarkDirty(Cell cell);
  void MarkSpreadDirty(Cell c, int entry, int exit);
  void CompactRayList(Cell cell);
  bool RayEntryLive(std::uint64_t entry) const;
  // Before cells are destroyed: subtracts the affected rays' contributions
  // around them. After the change: RetraceAround adds them back.
  AffectedRays UntraceAround(const std::vector<Cell>& destroyed);
  void RetraceAround(const AffectedRays& affected);
  bool PlanLocalRetrace(const RayTouch* touches, std::size_t count, std::uint32_t doomed_stamp,
                        std::vector<LocalRetrace>* plans);
  bool WalkOutsideRuns(const RayRecord& ray, const LocalRetrace* runs, std::size_t count,
                       std::vector<carving_internal::WalkStep>* path);
  void SubtractSteps(const std::vector<carving_internal::WalkStep>& path, std::uint32_t ray_slot,
                     bool skip_doomed, std::uint32_t doomed_stamp);
  void AddSteps(const std::vector<carving_internal::WalkStep>& path, std::uint32_t ray_slot);
  bool WalkSegment(const RayRecord& ray, Cell start, int entry, Cell stop,
                   std::vector<carving_internal::WalkStep>* path, bool* reached_stop) const;
  std::uint32_t NewRay(std::uint32_t camera_slot, std::uint32_t point_slot);
  void DeleteRay(std::uint32_t ray_slot);
  bool CameraEntryLive(std::uint64_t entry) const;

  // carver_manifold.cc: O, its boundary, growing and shrinking.
  static bool InO(Cell c) { return (c->info().flags & carving_internal::kInO) != 0; }
  bool IsFinite(Cell c) const { return !dt_.is_infinite(c); }
  // A retired cell whose destruction would lose or duplicate emitted
  // surface: in O, or next to an O cell.
  static bool CarriesEmittedSurface(Cell c) {
    if (InO(c)) return true;
    for (int i = 0; i < 4; ++i) {
      if (InO(c->neighbor(i))) return true;
    }
    return false;
  }
  bool CanJoin(Cell c) const;
  bool CanLeave(Cell c) const;
  bool SingleCellTest(Cell c, bool adding) const;
  // carver_body.cc
  void MarkBodyCells();
  // carver_bridge.cc
  bool Changeable(Cell c, bool adding, bool any_cell) const;
  // Toggles c's O flag and its vertices' O counts, not the boundary
  // bookkeeping of SetO: a tentative change, undone by a second call.
  void TrialFlip(Cell c) const;
  bool BridgeAt(Vertex v, bool adding, bool any_cell, std::size_t budget,
                std::vector<Cell>* bridge) const;
  bool TryBridgedChange(Cell c, bool adding, std::size_t budget, bool any_cell,
                        std::vector<Cell>* changed);
  bool IsRegular(Vertex v) const;
  void SetO(Cell c, bool in_o);
  void UpdateBoundaryFacet(Cell c, int i);
  void Grow();
  void Shrink(std::uint32_t in_region, const std::vector<Cell>& targets);
  bool TryGroupChange(Vertex v, bool adding, std::vector<Cell>* changed);
  // The several-at-once step at v evaluated without changing anything:
  // *star gets v's incident cells, *group the cells it would change (empty:
  // none can), *blocker the vertex that would not stay regular (null: v
  // itself, or none). True when the step would be kept.
  bool EvaluateGroupChange(Vertex v, bool adding, std::vector<Cell>* star, std::vector<Cell>* group,
                           Vertex* blocker) const;
  // True when v's memo says the step cannot be kept (and whether it would
  // be counted as an attempt).
  bool GroupMemoValid(Vertex v, bool adding, bool* attempted) const;
  bool GroupMemoUsable(bool adding) const { return !adding || group_memo_adding_; }
  // Numbers v's star (given in `star`) unless it is numbered already; false
  // when it is too large to be.
  bool NumberStar(Vertex v, const std::vector<Cell>& star);
  // Records a change in the stars of c's vertices other than an O flag
  // (invalidates their numbering and memos).
  void TouchVertices(Cell c) {
    const std::uint64_t t = ++change_clock_;
    for (int i = 0; i < 4; ++i) c->vertex(i)->info().changed = t;
  }
  void VertexRingRegion(const std::vector<Cell>& seed, int rings, std::uint32_t stamp,
                        std::vector<Cell>* region);
  // Star cache: between BeginStarPass and EndStarPass the topology must not
  // change (grow, and shrink with its regions); StarOf then enumerates each
  // vertex's star once and returns the stored copy afterwards, in CGAL's
  // enumeration order. Outside a pass StarOf enumerates every time. The
  // returned range is valid until the next StarOf call.
  void BeginStarPass() const;
  void EndStarPass() const { star_pass_active_ = false; }
  std::pair<const Cell*, std::size_t> StarOf(Vertex v) const;
  // Begins a star-cache pass and ends it when leaving the scope (also when
  // an exception leaves a stage midway).
  class StarPassScope {
   public:
    explicit StarPassScope(const Impl& impl) : impl_(impl) { impl_.BeginStarPass(); }
    ~StarPassScope() { impl_.EndStarPass(); }
    StarPassScope(const StarPassScope&) = delete;
    StarPassScope& operator=(const StarPassScope&) = delete;

   private:
    const Impl& impl_;
  };

  // carver_retire.cc
  void Retire(bool everything);
  void EmitAndRetire(const std::vector<Cell>& cells);
  void LockAround(const std::vector<Cell>& retired);
  // Moves the candidates all of whose cells are retired from their buckets
  // to removal_queue_, then removes this update's quota of the queue
  // (CarverOptions::retire_removal_spread).
  void RemoveRetiredVertices(const std::vector<Vertex>& candidates,
                             const std::vector<std::uint64_t>& bucket_keys);
  // Removes `removable` from the triangulation, block by block.
  void RemoveInBlocks(const std::vector<Vertex>& removable, const std::vector<Cell>& destroyed,
                      std::uint32_t removed_mark);
  void DeleteFarCameras(bool everything);
  void BucketAdd(Vertex v);
  std::uint64_t BucketKeyOf(const Point& p) const;

  // carver_moving.cc: points that later cameras saw through.
  void RemoveMovingPoints();
  void IndexCameraRays();
  bool SeenThrough(Vertex v, std::vector<Cell>* star);
  bool RemoveMovingVertex(Vertex v);

  // carver_extract.cc
  void BuildMesh(const std::vector<std::array<Vertex, 3>>& triangles, TriangleMesh* mesh) const;
  void FacetTriangle(Cell c, int i, std::array<Vertex, 3>* tri) const;

  CarverOptions options_;
  RetiredSurfaceSink* sink_;
  Dt dt_;
  std::int64_t w1_, w2_, w3_, threshold_;
  double cone_stop_squared_m2_ = 0.0;
  bool spread_marks_dirty_ = false;  // a cell's vote can free it without a traversal

  std::uint64_t next_cell_id_ = 1;
  std::uint32_t stamp_ = 0;
  std::uint32_t update_counter_ = 0;
  std::uint64_t epoch_ = 1;  // bumped whenever cells are destroyed
  // Validity of the vertices' cached incident-cell counts. Bumped only by
  // the bootstrap; otherwise the vertices whose star is about to change (the
  // vertices of the cells an insertion or removal destroys) are invalidated
  // one by one (InvalidateCellCounts), so the counts of the rest survive
  // from update to update.
  std::uint64_t count_epoch_ = 1;
  // Clock of the vertices' `changed` stamps (several-at-once memo).
  std::uint64_t change_clock_ = 1;
  // Whether an adding step's cells depend only on flags and traversals
  // (CanJoin does not read the vote): require_traversal and w1 >= the
  // threshold. Otherwise adding steps are not memoised.
  bool group_memo_adding_ = false;
  void InvalidateCellCounts(const std::vector<Cell>& doomed_cells);

  std::vector<CameraRecord> cameras_;
  // Deleted cameras that live points still name in PointRecord::released,
  // with the number of such points (LiveInput).
  struct ReleasedCamera {
    MapCamera camera;
    std::uint32_t points = 0;
  };
  std::unordered_map<CameraId, ReleasedCamera> released_cameras_;
  std::vector<std::uint32_t> free_cameras_;
  std::unordered_map<CameraId, std::uint32_t> camera_slots_;
  std::vector<PointRecord> points_;
  std::vector<std::uint32_t> free_points_;
  std::unordered_map<PointId, std::uint32_t> point_slots_;
  std::vector<RayRecord> rays_;
  std::vector<std::uint32_t> free_rays_;
  std::uint64_t live_rays_ = 0;
  std::uint64_t live_points_ = 0;
  std::vector<std::uint32_t> pending_;         // deferred point slots
  std::vector<std::uint32_t> update_cameras_;  // camera slots added in this update

  std::unordered_set<std::uint64_t> steiner_keys_;
  std::vector<Candidate> pending_steiner_;
  // Live surface: the O cells owning a facet between them and a non-O cell,
  // neither retired (facets in each cell's boundary_mask).
  std::vector<Cell> boundary_cells_;
  std::uint64_t boundary_facets_ = 0;
  std::uint32_t vote_epoch_ = 0;  // bumped at the start of every grow and shrink pass
  std::uint64_t o_cells_ = 0;
  std::unordered_map<std::uint64_t, std::vector<Vertex>> buckets_;
  // Retired vertices waiting for removal, oldest first; not in buckets_.
  std::deque<Vertex> removal_queue_;
  Eigen::Vector3d newest_camera_ = Eigen::Vector3d::Zero();
  bool have_camera_ = false;

  // Buffers of single calls, members only so that they keep their capacity
  // from call to call (no per-call allocation, no function-local statics).
  // One per function that needs it, and no function holding one calls
  // another that uses the same; what they hold means nothing between calls.
  struct BridgeScratch {
    std::vector<Cell> star;
    carving_internal::AddressIndex index;  // star cell -> its index in `star`
    std::vector<std::uint32_t> adjacent;   // 3 per star cell: neighbours across facets at v
    std::vector<std::uint8_t> in;
    std::vector<std::uint32_t> label;
    std::vector<std::uint32_t> queue;
    std::vector<std::uint32_t> cost;
    std::vector<std::uint32_t> parent;
    std::vector<std::uint32_t> sizes;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> heap;
    std::vector<Cell> added;
    std::vector<Cell> cells;
    std::vector<Vertex> work;
  };
  struct Scratch {
    std::vector<carving_internal::WalkStep> trace_path;     // TraceRay
    std::vector<carving_internal::WalkStep> untrace_path;   // UntraceRay
    std::vector<carving_internal::WalkStep> plan_run;       // PlanLocalRetrace
    std::vector<carving_internal::WalkStep> plan_all_runs;  // PlanLocalRetrace
    std::vector<carving_internal::WalkStep> retrace_added;  // RetraceAround
    std::vector<carving_internal::WalkStep> retrace_path;   // RetraceAround
    std::vector<Cell> new_cells;                            // AssignIdsAround
    std::vector<Cell> undone_cells;                         // UndoInsertion
    std::vector<Cell> group_star;                           // TryGroupChange
    std::vector<Cell> group_cells;                          // TryGroupChange
    std::vector<Vertex> group_vertices;                     // EvaluateGroupChange
    carving_internal::ManifoldScratch manifold;             // the manifold tests
    BridgeScratch bridge;                                   // TryBridgedChange
    std::vector<Cell> body_queue;                           // MarkBodyCells
  };
  mutable Scratch scratch_;

  mutable std::vector<Cell> star_store_;    // StarOf: stars of the current pass
  mutable std::vector<Cell> star_scratch_;  // StarOf outside a pass
  mutable std::uint32_t star_pass_ = 0;
  mutable bool star_pass_active_ = false;

  std::vector<Cell> dirty_;  // cells whose vote may have risen in this update
  // Body cells not in O when MarkBodyCells ran (valid until the topology changes).
  std::vector<Cell> body_outside_o_;
  std::vector<Cell> shrunk_;  // cells removed from O in this update
  CarverStats stats_;
  CarverStats totals_;
  std::vector<RemovedPoint> removed_as_moving_;  // by the current (last) Update
  CameraId newest_camera_id_ = 0;
  // Per camera slot, its traced rays bucketed by direction in the camera
  // frame (cells of moving_pass_angle_deg), rebuilt by each
  // RemoveMovingPoints; and SeenThrough's buffer.
  struct MovingIndexedRay {
    Eigen::Vector3d direction;  // unit, camera frame
    double length = 0.0;        // m
    std::uint32_t point = 0;    // point slot
  };
  struct MovingRayIndex {
    std::unordered_map<std::uint64_t, std::vector<MovingIndexedRay>> buckets;
  };
  std::vector<MovingRayIndex> moving_index_;
  std::vector<double> moving_angles_;
};

}  // namespace edgecarve
