// The vehicle's own body: known free space around each live camera.
//
// A costmap clears the robot's footprint because the robot is there; the
// same holds for the volume the car occupied at each of its poses. Rays
// alone rarely carve it: the camera looks forward and slightly down, so the
// cells beside and below it, down to the road, are crossed by no ray, and
// the manifold then closes over the driven corridor.
#include <algorithm>
#include <cmath>

#include "core/carving/carver_impl_internal.h"

namespace edgecarve {
namespace {

using carving_internal::kBody;

// Bound on the cells one body walk visits.
constexpr std::size_t kMaxBodyCells = 20000;

// Whether tetrahedron t (vertices in the box frame) meets the axis-aligned
// box: separating axes among the box's three axes and the tetrahedron's four
// face normals. The edge-edge axes are left out, so a cell that passes
// within a few centimetres of a box edge may count as meeting it.
bool TetMeetsBox(const Eigen::Vector3d (&t)[4], const std::vector<double>& b) {
  for (int a = 0; a < 3; ++a) {
    double lo = t[0][a];
    double hi = t[0][a];
    for (int k = 1; k < 4; ++k) {
      lo = std::min(lo, t[k][a]);
      hi = std::max(hi, t[k][a]);
    }
    if (hi < b[2 * a] || lo > b[2 * a + 1]) return false;
  }
  static constexpr int kFaces[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};
  for (const auto& f : kFaces) {
    const Eigen::Vector3d n = (t[f[1]] - t[f[0]]).cross(t[f[2]] - t[f[0]]);
    double tet_lo = t[0].dot(n);
    double tet_hi = tet_lo;
    for (int k = 1; k < 4; ++k) {
      tet_lo = std::min(tet_lo, t[k].dot(n));
      tet_hi = std::max(tet_hi, t[k].dot(n));
    }
    const double centre =
        0.5 * (n.x() * (b[0] + b[1]) + n.y() * (b[2] + b[3]) + n.z() * (b[4] + b[5]));
    const double radius = 0.5 * (std::abs(n.x()) * (b[1] - b[0]) + std::abs(n.y()) * (b[3] - b[2]) +
                                 std::abs(n.z()) * (b[5] - b[4]));
    if (tet_hi < centre - radius || tet_lo > centre + radius) return false;
  }
  return true;
}

}  // namespace

// Flags the cells meeting the body box of every live camera near the
// newest one: a walk over neighbours from the camera's cell (the box is
// convex, so the cells meeting it are connected). Flags live as long as
// their cell: cells an insertion creates get them here again, before growing.
void Carver::Impl::MarkBodyCells() {
  body_outside_o_.clear();  // handles of an earlier update may be gone
  if (!options_.HasBody() || !have_camera_ || dt_.dimension() < 3) return;
  const double r2 = options_.body_refresh_m * options_.body_refresh_m;
  std::vector<Cell>& queue = scratch_.body_queue;
  for (CameraRecord& cam : cameras_) {
    if (!cam.alive) continue;
    const Eigen::Vector3d centre(cam.center.x(), cam.center.y(), cam.center.z());
    if ((centre - newest_camera_).squaredNorm() > r2) continue;
    const Cell start = CameraCell(cam, Cell());
    if (start == Cell()) continue;
    const Eigen::Matrix3d camera_from_world = cam.world_from_camera_rotation.transpose();
    const std::uint32_t seen = NewStamp();
    queue.assign(1, start);
    start->info().stamp = seen;
    for (std::size_t k = 0; k < queue.size() && k < kMaxBodyCells; ++k) {
      const Cell c = queue[k];
      if (dt_.is_infinite(c)) continue;
      Eigen::Vector3d t[4];
      for (int i = 0; i < 4; ++i) {
        const Point& p = c->vertex(i)->point();
        t[i] = camera_from_world * (Eigen::Vector3d(p.x(), p.y(), p.z()) - centre);
      }
      if (!TetMeetsBox(t, options_.body_box_m)) continue;
      for (int i = 0; i < 4; ++i) {
        const Cell n = c->neighbor(i);
        if (n->info().stamp == seen) continue;
        n->info().stamp = seen;
        queue.push_back(n);
      }
      if (!InO(c)) body_outside_o_.push_back(c);
      if (c->info().flags & kBody) continue;
      c->info().flags |= kBody;
      TouchVertices(c);  // CanJoin reads the flag: several-at-once memos are stale
      ++stats_.body_cells;
      MarkDirty(c);
    }
  }
}

}  // namespace edgecarve
