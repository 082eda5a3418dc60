// CGAL types of the carving back-end. Internal: included only by
// core/carving/*.cc and the carving tests, never by public headers.
#pragma once

#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_cell_base_with_info_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

#include <cstdint>
#include <limits>
#include <vector>

namespace edgecarve::carving_internal {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;

inline constexpr std::uint32_t kNoSlot = std::numeric_limits<std::uint32_t>::max();

// Stars of at most this many cells are numbered (several-at-once memo).
inline constexpr std::uint8_t kNoStarSlot = 0xFF;
inline constexpr std::size_t kMaxNumberedStar = 128;

// Cell flags.
inline constexpr std::uint8_t kInO = 1;      // outside set O (carved, free space)
inline constexpr std::uint8_t kLocked = 2;   // O-status frozen (near retired space)
inline constexpr std::uint8_t kRetired = 4;  // surface already emitted to the sink
// Inside the vehicle body of a live camera: known free space.
inline constexpr std::uint8_t kBody = 8;

// Votes are integers in units of 1/kVoteScale of one w1 vote (exact: no
// drift with the order of operations).
inline constexpr std::int64_t kVoteScale = 1000;

// A cell stores only counts of the live rays crossing it; its vote, which
// includes the Inverse Cone spreading of the rays crossing its neighbours,
// is evaluated from the counts around it when needed (Carver::Impl::Vote).
struct CellInfo {
  std::uint64_t id = 0;          // stable id from a counter; 0 = fresh from CGAL
  std::uint32_t traversals = 0;  // live rays whose walk crosses this cell
  // lateral[j]: live rays crossing this cell strictly between their camera
  // cell and their point's cell that neither enter nor leave through facet j
  // (the facets across which the Inverse Cone spreads their vote).
  std::uint32_t lateral[4] = {0, 0, 0, 0};
  std::uint32_t stamp = 0;        // scratch marker for de-duplicated local sets
  std::uint32_t stamp2 = 0;       // second scratch marker (nested sets)
  std::uint32_t queued = 0;       // grow/shrink pass in whose queue the cell waits
  std::uint32_t expanded = 0;     // shrink pass that already queued this cell's neighbours
  std::uint32_t dirty_stamp = 0;  // update in which the cell was last traversed
  // Vote() memo, valid while vote_epoch equals the carver's (within one grow
  // or shrink pass, where no count changes).
  std::int64_t vote_cache = 0;
  std::uint32_t vote_epoch = 0;
  // Inflow memo (same validity): the lateral counts of all finite
  // neighbours across their facets toward this cell (Carver::Impl::Inflow).
  std::uint32_t inflow_epoch = 0;
  std::uint64_t inflow_cache = 0;
  // Live surface: bit i set when facet i is a boundary facet of O owned by
  // this O cell; boundary_slot is its index in the carver's boundary list.
  std::uint32_t boundary_slot = kNoSlot;
  std::uint8_t boundary_mask = 0;
  std::uint8_t flags = 0;
  // Number of this cell in the star of its vertex i (VertexInfo::o_mask),
  // kNoStarSlot: none.
  std::uint8_t star_slot[4] = {kNoStarSlot, kNoStarSlot, kNoStarSlot, kNoStarSlot};
  // (ray slot << 32 | ray generation) of rays that traversed this cell;
  // entries whose generation no longer matches are stale and compacted lazily.
  std::vector<std::uint64_t> rays;
};

enum class VertexKind : std::uint8_t { kUnset = 0, kPoint = 1, kSteiner = 2 };

struct VertexInfo {
  std::uint64_t key = 0;         // point id, or packed Steiner grid index
  std::uint32_t slot = kNoSlot;  // point slot (points only)
  VertexKind kind = VertexKind::kUnset;
  // Incident cells flagged kInO (retired ones included): makes "does v touch
  // O" constant time in the single-cell test.
  std::uint32_t o_cells = 0;
  std::uint32_t stamp = 0;  // scratch marker (shrink regions)
  std::uint32_t visit = 0;  // scratch marker (vertices expanded by ring regions)
  // Number of incident cells (infinite ones included), valid while
  // cell_count_epoch equals the carver's count epoch (reset to 0 when the
  // star changes): with o_cells it
  // answers "does v touch a cell outside O" without enumerating its star.
  std::uint32_t cell_count = 0;
  std::uint64_t cell_count_epoch = 0;
  // Memo of a several-at-once step at this vertex that changed nothing
  // (Carver::Impl::TryGroupChange). What such a step reads in a vertex's
  // star is its topology, the cells' lock, retired and traversed state
  // (a change stamps `changed` with the carver's change clock) and their O
  // flags: while the star is unchanged (changed <= numbered), its cells are
  // numbered (CellInfo::star_slot) and `o_mask` holds their O flags by
  // number, kept by SetO. The memo holds the O flags of this vertex and of
  // the vertex whose regularity refused the step (`group_memo_blocker`,
  // null: this vertex, or no cell could change) at group_memo_time; while
  // neither star changed otherwise and both masks are equal, the step
  // refuses again.
  std::uint64_t changed = 0;
  std::uint64_t numbered = 0;  // 0: star not numbered
  // The star's numbering and o_mask are current (see above).
  bool StarNumbered() const { return numbered != 0 && changed <= numbered; }
  std::uint64_t o_mask[2] = {0, 0};
  std::uint64_t group_memo_time = 0;  // 0: no memo
  std::uint64_t group_memo_mask[2] = {0, 0};
  std::uint64_t group_memo_blocker_mask[2] = {0, 0};
  const VertexInfo* group_memo_blocker = nullptr;
  std::uint8_t group_memo = 0;  // kGroupMemo* bits
  bool doomed = false;          // in Carver::Impl::removal_queue_ (retirement)
  bool near_retired = false;    // incident to a retired cell: its cells are locked
  // Scratch of mesh building (Carver::Impl::BuildMesh): the vertex's index
  // in the mesh being built; only meaningful inside one BuildMesh call.
  std::uint32_t mesh_index = kNoSlot;
  // Star cache of one grow or shrink pass (Carver::Impl::StarOf): the
  // vertex's incident cells are star_size entries of the carver's star store
  // from star_begin, valid while star_pass equals the carver's pass.
  std::uint32_t star_pass = 0;
  std::uint32_t star_begin = 0;
  std::uint32_t star_size = 0;
};
inline constexpr std::uint8_t kGroupMemoAdding = 1;     // the step added cells to O
inline constexpr std::uint8_t kGroupMemoAttempted = 2;  // some cell could change (counted)

using Vb = CGAL::Triangulation_vertex_base_with_info_3<VertexInfo, K>;
using Cb = CGAL::Triangulation_cell_base_with_info_3<CellInfo, K,
                                                     CGAL::Delaunay_triangulation_cell_base_3<K>>;
using Tds = CGAL::Triangulation_data_structure_3<Vb, Cb>;
using Dt = CGAL::Delaunay_triangulation_3<K, Tds, CGAL::Fast_location>;
using Cell = Dt::Cell_handle;
using Vertex = Dt::Vertex_handle;

// Facet i of a positively oriented cell, ordered so that its normal
// (b - a) x (c - a) points into the cell (toward vertex i).
inline void FacetTowardInside(int i, int out[3]) {
  if (i % 2 == 1) {
    out[0] = (i + 1) & 3;
    out[1] = (i + 2) & 3;
    out[2] = (i + 3) & 3;
  } else {
    out[0] = (i + 1) & 3;
    out[1] = (i + 3) & 3;
    out[2] = (i + 2) & 3;
  }
}

}  // namespace edgecarve::carving_internal
