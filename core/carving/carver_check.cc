// Brute-force self checks and the critical-artifact counter (whole-
// triangulation scans: tests and evaluation only).
#include <algorithm>
#include <cmath>
#include <sstream>
#include <unordered_map>

#include "core/carving/carver_impl_internal.h"

namespace edgecarve {

using carving_internal::kInO;
using carving_internal::kLocked;
using carving_internal::kRetired;
using carving_internal::WalkStep;

std::string Carver::Impl::CheckInvariants() const {
  std::ostringstream problems;
  if (dt_.dimension() < 3) return "";
  if (!dt_.is_valid()) problems << "CGAL is_valid() failed; ";
  const ExpectedCounts expected = RecomputeRayCounts(&problems);
  const std::unordered_set<std::uint64_t> boundary = CheckCells(expected, &problems);
  CheckLockRule(&problems);
  CheckVertexCaches(&problems);
  CheckBoundaryList(boundary, &problems);
  // Released cameras are kept exactly while live points name them.
  std::unordered_map<CameraId, std::uint32_t> named;
  for (const PointRecord& p : points_) {
    if (p.state == PointState::kFree) continue;
    for (CameraId id : p.released) ++named[id];
  }
  for (const auto& [id, kept] : released_cameras_) {
    const auto it = named.find(id);
    if (it == named.end() || it->second != kept.points) {
      problems << "released camera " << id << " counts " << kept.points << " points, "
               << (it == named.end() ? 0 : it->second) << " name it; ";
    }
  }
  if (named.size() != released_cameras_.size()) problems << "a released camera is missing; ";
  return problems.str();
}

// Votes and traversal counts recomputed from every traced ray, and each
// traversal's entry in its cell's ray list.
ExpectedCounts Carver::Impl::RecomputeRayCounts(std::ostringstream* problems) const {
  ExpectedCounts expected;
  std::vector<WalkStep> path;
  std::uint64_t traced = 0;
  std::uint64_t idle = 0;
  for (std::uint32_t r = 0; r < rays_.size(); ++r) {
    const RayRecord& ray = rays_[r];
    idle += ray.state == RayState::kIdle;
    if (ray.state != RayState::kTraced) continue;
    ++traced;
    const CameraRecord& cam = cameras_[ray.camera];
    const PointRecord& pt = points_[ray.point];
    const Cell start = carving_internal::LocatePerturbed(dt_, cam.center, Cell());
    if (!cam.alive || pt.state != PointState::kInserted ||
        !carving_internal::WalkToVertex(dt_, start, cam.center, pt.vertex, &path)) {
      *problems << "traced ray " << r << " no longer walks; ";
      continue;
    }
    const std::uint64_t entry =
        (static_cast<std::uint64_t>(r) << 32) | (ray.generation & kEntryGenerationMask);
    for (std::size_t k = 0; k < path.size(); ++k) {
      const Cell c = path[k].cell;
      carving_internal::ExpectedCellCounts& e = expected[c->info().id];
      e.vote += w1_;
      ++e.traversals;
      const auto& list = c->info().rays;
      const std::uint64_t coded = entry | EntryStepCode(path[k].entry, path[k].exit);
      if (std::find(list.begin(), list.end(), coded) == list.end()) {
        *problems << "ray " << r << " missing from cell " << c->info().id << " ray list; ";
      }
      if (!Spreads(path[k], pt.vertex->point())) continue;
      for (int j = 0; j < 4; ++j) {
        if (j == path[k].entry || j == path[k].exit) continue;
        ++e.lateral[j];
        const Cell n = c->neighbor(j);
        if (dt_.is_infinite(n)) continue;
        expected[n->info().id].vote += w2_;
        for (int l = 0; l < 4; ++l) {
          const Cell m = n->neighbor(l);
          if (m == c || dt_.is_infinite(m)) continue;
          expected[m->info().id].vote += w3_;
        }
      }
    }
  }
  if (traced != live_rays_ - idle) *problems << "live ray count mismatch; ";
  return expected;
}

// Per finite cell: unique id, the lazily evaluated vote against the explicit
// sum and the inflow form, the ray-list entries, and the O count.
std::unordered_set<std::uint64_t> Carver::Impl::CheckCells(const ExpectedCounts& expected,
                                                           std::ostringstream* problems) const {
  std::uint64_t o_count = 0;
  std::unordered_set<std::uint64_t> ids;
  std::unordered_set<std::uint64_t> boundary;
  int vote_errors = 0;
  for (auto c = dt_.finite_cells_begin(); c != dt_.finite_cells_end(); ++c) {
    const auto& info = c->info();
    if (info.id == 0 || !ids.insert(info.id).second) *problems << "bad or repeated cell id; ";
    const auto it = expected.find(info.id);
    const carving_internal::ExpectedCellCounts e =
        it == expected.end() ? carving_internal::ExpectedCellCounts() : it->second;
    const std::int64_t vote = Vote(c);
    if (VoteFromInflow(c, false) != vote && vote_errors++ < 5) {
      *problems << "cell " << info.id << " inflow vote " << VoteFromInflow(c, false)
                << " differs from the 2-ring sum " << vote << "; ";
    }
    const bool lateral_ok =
        std::equal(std::begin(e.lateral), std::end(e.lateral), std::begin(info.lateral));
    if ((e.vote != vote || e.traversals != info.traversals || !lateral_ok) && vote_errors++ < 5) {
      *problems << "cell " << info.id << " vote " << vote << "/" << info.traversals
                << (lateral_ok ? "" : " (lateral counts differ)") << " expected " << e.vote << "/"
                << e.traversals << "; ";
    }
    // Exactly one live ray-list entry per live traversal (a local retrace
    // that left an entry behind would make a later one walk a wrong stretch).
    const auto live_entries = static_cast<std::uint32_t>(
        std::count_if(info.rays.begin(), info.rays.end(),
                      [this](std::uint64_t entry) { return RayEntryLive(entry); }));
    if (live_entries != info.traversals && vote_errors++ < 5) {
      *problems << "cell " << info.id << " has " << live_entries << " live ray entries for "
                << info.traversals << " traversals; ";
    }
    if (info.flags & kInO) {
      if (!(info.flags & kRetired)) ++o_count;
      for (int i = 0; i < 4; ++i) {
        const Cell n = c->neighbor(i);
        if (!InO(n) && !(info.flags & kRetired) && !(n->info().flags & kRetired)) {
          boundary.insert(info.id * 4 + static_cast<std::uint64_t>(i));
        }
      }
    }
  }
  if (o_count != o_cells_) *problems << "O count " << o_cells_ << " vs " << o_count << "; ";
  return boundary;
}

// Lock rule: a changeable cell shares no vertex with a retired cell.
void Carver::Impl::CheckLockRule(std::ostringstream* problems) const {
  std::unordered_set<std::uint64_t> retired_vertices;
  for (auto c = dt_.finite_cells_begin(); c != dt_.finite_cells_end(); ++c) {
    if (!(c->info().flags & kRetired)) continue;
    for (int i = 0; i < 4; ++i) retired_vertices.insert(c->vertex(i)->info().key);
  }
  for (auto c = dt_.finite_cells_begin(); c != dt_.finite_cells_end(); ++c) {
    if (c->info().flags & (kLocked | kRetired)) continue;
    for (int i = 0; i < 4; ++i) {
      if (retired_vertices.count(c->vertex(i)->info().key)) {
        *problems << "unlocked cell " << c->info().id << " touches retired space; ";
        break;
      }
    }
  }
}

// What the vertices cache: O-incidence counts, incident-cell counts, star
// numberings with their O masks, several-at-once memos. Stops at the first
// stale vertex.
void Carver::Impl::CheckVertexCaches(std::ostringstream* problems) const {
  std::unordered_map<std::uint64_t, std::uint32_t> incident_o;
  for (auto c = dt_.all_cells_begin(); c != dt_.all_cells_end(); ++c) {
    if (!InO(c)) continue;
    for (int i = 0; i < 4; ++i) ++incident_o[c->vertex(i)->info().key];
  }
  for (auto v = dt_.finite_vertices_begin(); v != dt_.finite_vertices_end(); ++v) {
    const auto it = incident_o.find(v->info().key);
    if (v->info().o_cells != (it == incident_o.end() ? 0U : it->second)) {
      *problems << "vertex " << v->info().key << " O-incidence count " << v->info().o_cells
                << " is stale; ";
      break;
    }
    // A cached incident-cell count claimed valid for this topology epoch.
    if (v->info().cell_count_epoch == count_epoch_) {
      std::vector<Cell> star;
      dt_.incident_cells(v, std::back_inserter(star));
      if (star.size() != v->info().cell_count) {
        *problems << "vertex " << v->info().key << " cached cell count " << v->info().cell_count
                  << " vs " << star.size() << "; ";
        break;
      }
    }
    // A numbered star: every cell knows its number and o_mask its O flags.
    const carving_internal::VertexInfo& vi = v->info();
    if (vi.StarNumbered()) {
      std::vector<Cell> star;
      dt_.incident_cells(v, std::back_inserter(star));
      std::uint64_t mask[2] = {0, 0};
      std::uint64_t seen[2] = {0, 0};
      bool slots_ok = star.size() <= carving_internal::kMaxNumberedStar;
      for (const Cell& c : star) {
        const std::uint8_t slot = c->info().star_slot[c->index(v)];
        const std::uint64_t bit = std::uint64_t{1} << (slot & 63);
        if (slot >= star.size() || (seen[slot >> 6] & bit) != 0) {
          slots_ok = false;  // out of range or two cells with one number
          break;
        }
        seen[slot >> 6] |= bit;
        if (InO(c)) mask[slot >> 6] |= bit;
      }
      if (!slots_ok || mask[0] != vi.o_mask[0] || mask[1] != vi.o_mask[1]) {
        *problems << "vertex " << vi.key << " star numbering or O mask is stale; ";
        break;
      }
    }
    // A several-at-once memo claimed valid: the step, evaluated now, must
    // still change nothing and be counted the same way.
    const bool adding = (vi.group_memo & carving_internal::kGroupMemoAdding) != 0;
    bool attempted = false;
    if (GroupMemoValid(v, adding, &attempted)) {
      std::vector<Cell> star;
      std::vector<Cell> group;
      Vertex blocker;
      if (EvaluateGroupChange(v, adding, &star, &group, &blocker) || group.empty() == attempted) {
        *problems << "vertex " << v->info().key << " several-at-once memo is stale; ";
        break;
      }
    }
  }
}

// The live surface list against the boundary facets the cell scan found.
void Carver::Impl::CheckBoundaryList(const std::unordered_set<std::uint64_t>& boundary,
                                     std::ostringstream* problems) const {
  if (boundary.size() != boundary_facets_) {
    *problems << "boundary size " << boundary_facets_ << " vs " << boundary.size() << "; ";
  }
  std::uint64_t listed = 0;
  for (std::size_t k = 0; k < boundary_cells_.size(); ++k) {
    const Cell& c = boundary_cells_[k];
    if (c->info().boundary_slot != k || c->info().boundary_mask == 0) {
      *problems << "boundary list slot mismatch; ";
    }
    for (int i = 0; i < 4; ++i) {
      if (!(c->info().boundary_mask & (1U << i))) continue;
      ++listed;
      const std::uint64_t key = c->info().id * 4 + static_cast<std::uint64_t>(i);
      if (boundary.count(key) == 0) *problems << "stale boundary facet " << key << "; ";
    }
  }
  if (listed != boundary_facets_) *problems << "boundary facet count mismatch; ";
}

std::uint64_t Carver::Impl::CountCriticalArtifacts() const {
  if (dt_.dimension() < 3) return 0;
  const double max_angle = options_.artifact_angle_deg * M_PI / 180.0;
  const double range_sq = options_.max_ray_length_m * options_.max_ray_length_m;
  std::vector<Eigen::Vector3d> cams;
  for (const CameraRecord& c : cameras_) {
    if (c.alive) cams.emplace_back(c.center.x(), c.center.y(), c.center.z());
  }
  auto candidate = [&](Cell c) {
    return !dt_.is_infinite(c) && !InO(c) && c->info().traversals > 0 &&
           !(c->info().flags & kRetired);
  };
  auto critical_edge = [&](const Point& pa, const Point& pb) {
    const Eigen::Vector3d a(pa.x(), pa.y(), pa.z());
    const Eigen::Vector3d b(pb.x(), pb.y(), pb.z());
    const Eigen::Vector3d mid = 0.5 * (a + b);
    for (const Eigen::Vector3d& c : cams) {
      if ((mid - c).squaredNorm() > range_sq) continue;
      const Eigen::Vector3d da = a - c;
      const Eigen::Vector3d db = b - c;
      const double angle = std::atan2(da.cross(db).norm(), da.dot(db));
      if (angle > max_angle) return true;
    }
    return false;
  };
  std::unordered_set<std::uint64_t> seen;
  std::uint64_t count = 0;
  std::vector<Cell> stack;
  for (auto it = dt_.finite_cells_begin(); it != dt_.finite_cells_end(); ++it) {
    const Cell start = it;
    if (!candidate(start) || seen.count(start->info().id)) continue;
    bool critical = false;
    stack.assign(1, start);
    seen.insert(start->info().id);
    while (!stack.empty()) {
      const Cell c = stack.back();
      stack.pop_back();
      for (int i = 0; i < 4 && !critical; ++i) {
        for (int j = i + 1; j < 4 && !critical; ++j) {
          critical = critical_edge(c->vertex(i)->point(), c->vertex(j)->point());
        }
      }
      for (int i = 0; i < 4; ++i) {
        const Cell n = c->neighbor(i);
        if (candidate(n) && seen.insert(n->info().id).second) stack.push_back(n);
      }
    }
    if (critical) ++count;
  }
  return count;
}

}  // namespace edgecarve
