// A generated drive with traffic end to end, in process: edgecarve-sim
// --traffic, the edge-point front-end, the carving back-end with moving-point
// removal off and on, and the mover figures of tools/eval. Asserts that the
// movers do reach the map (what docs/MOVING_OBJECTS.md measures), that the
// figures are computed, and that removal keeps the back-end's invariants
// and does not eat the static map.
#include <gtest/gtest.h>

#include <cstdio>

#include "core/carving/carver.h"
#include "core/frontend/edge_point_frontend.h"
#include "core/mesh/mesh_topology.h"
#include "core/mesh/ply.h"
#include "drivers/replay/kitti_raw.h"
#include "tests/common/test_support.h"
#include "tools/eval/movers.h"
#include "tools/sim/simulator.h"

namespace edgecarve {
namespace {

constexpr int kFrames = 40;

struct CarveRun {
  TriangleMesh mesh;
  CarverStats totals;
  std::vector<PointId> removed;
};

CarveRun Carve(const std::vector<MapUpdate>& updates, bool moving) {
  CarverOptions options;
  options.moving_removal_enabled = moving;
  Carver carver(options);
  CarveRun run;
  for (std::size_t k = 0; k < updates.size(); ++k) {
    const CarverStats s = carver.Update(updates[k]);
    EXPECT_EQ(s.cameras_outside_o, 0U) << "update " << k;
    EXPECT_EQ(s.walk_failures, 0U) << "update " << k;
    for (const RemovedPoint& p : carver.RemovedAsMoving()) run.removed.push_back(p.id);
  }
  carver.ExtractLiveMesh(&run.mesh);
  run.totals = carver.Totals();
  return run;
}

TEST(Traffic, MoversReachTheMapAndRemovalKeepsTheInvariants) {
  const testing::TempDir dir;
  sim::SimOptions options;
  options.seed = 1;
  options.frames = kFrames;
  options.supersampling = 1;
  options.traffic = true;
  options.lidar = false;
  const std::filesystem::path drive_dir = sim::WriteDrive(options, dir.path()).drive_dir;
  const KittiRawDrive drive = KittiRawDrive::Open(drive_dir);
  EdgePointFrontend frontend(FrontendOptions(), drive.Intrinsics());
  std::vector<MapUpdate> updates;
  std::size_t map_points = 0;
  for (std::size_t i = 0; i < drive.NumFrames(); ++i) {
    Frame frame;
    frame.sequence = drive.FileIndex(i);
    frame.time_ns = drive.FrameTime(i);
    frame.image = drive.LoadImage(i);
    const FrontendResult result = frontend.ProcessFrame(frame, drive.WorldFromCamera(i));
    if (result.update) updates.push_back(*result.update);
  }
  updates.push_back(frontend.Finish());
  for (const MapUpdate& u : updates) map_points += u.points.size();

  const std::vector<eval::MoverBox> boxes = eval::ReadMovers(drive_dir / "movers.txt");
  const TriangleMesh static_surface = ReadPlyFile(drive_dir / "gt_mesh.ply");
  const CarveRun off = Carve(updates, false);
  const CarveRun on = Carve(updates, true);
  const eval::MoversReport a = eval::MoverFigures(boxes, 0, kFrames, off.mesh, updates,
                                                  &static_surface, eval::MoverOptions());
  const eval::MoversReport b = eval::MoverFigures(
      boxes, 0, kFrames, on.mesh, updates, &static_surface, eval::MoverOptions(), &on.removed);
  std::printf(
      "traffic: %zu map points, %zu on movers; off: %zu of %zu mesh points on movers, %.1f m^2 "
      "past area; on: %zu removed (%zu on movers), %zu of %zu mesh points on movers, %.1f m^2\n",
      a.map_points, a.map_points_on_movers, a.mesh_points_on_movers, a.mesh_points, a.past_area_m2,
      b.removed, b.removed_on_movers, b.mesh_points_on_movers, b.mesh_points, b.past_area_m2);
  EXPECT_EQ(a.map_points, map_points);
  EXPECT_GE(a.movers, 4U);
  // The problem is real: the movers leave points and surface in the map.
  EXPECT_GT(a.map_points_on_movers, 30U);
  EXPECT_GT(a.mesh_points_on_movers, 30U);
  EXPECT_GT(a.past_area_m2, 2.0);
  // Removal: the meshes stay oriented manifolds, the static map stays.
  EXPECT_TRUE(AnalyzeTopology(off.mesh).IsOrientedManifold());
  EXPECT_TRUE(AnalyzeTopology(on.mesh).IsOrientedManifold());
  EXPECT_EQ(on.totals.points_removed_moving, on.removed.size());
  EXPECT_EQ(off.totals.points_removed_moving, 0U);
  EXPECT_LT(static_cast<double>(on.removed.size()), 0.02 * static_cast<double>(map_points));
  EXPECT_EQ(b.removed_unknown, 0U);
}

}  // namespace
}  // namespace edgecarve
