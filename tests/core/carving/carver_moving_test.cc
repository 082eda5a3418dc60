// Moving-point removal (core/carving/carver_moving.cc): a point that later
// cameras see past on all sides goes with its rays; static points stay, and
// the invariants (oriented manifold, cameras in O, exact votes) hold.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/carving/carver.h"
#include "core/common/options.h"
#include "core/mesh/mesh_topology.h"
#include "tests/core/carving/carver_test_support.h"

namespace edgecarve {
namespace {

CarverOptions MovingOptions() {
  CarverOptions o = testing::SmallCarverOptions();
  o.moving_removal_enabled = true;
  return o;
}

// Camera at (x, 0, 1.5) looking along +x (camera x right = world -y,
// y down = world -z, z forward = world +x).
MapCamera CameraAt(CameraId id, double x) {
  MapCamera c;
  c.id = id;
  c.time_ns = static_cast<TimestampNs>(id) * 100'000'000;
  Eigen::Matrix3d r;
  r.col(0) = Eigen::Vector3d(0, -1, 0);
  r.col(1) = Eigen::Vector3d(0, 0, -1);
  r.col(2) = Eigen::Vector3d(1, 0, 0);
  c.world_from_camera = Rigid3d::Identity();
  c.world_from_camera.linear() = r;
  c.world_from_camera.translation() = Eigen::Vector3d(x, 0.0, 1.5);
  return c;
}

constexpr PointId kFloating = 1;   // in free space: what a mover leaves
constexpr PointId kPoleFirst = 2;  // a pole: points 2..11
constexpr double kWallX = 10.0;

// Update k: camera k; the floating point and the pole seen by cameras 0
// and 1; a fresh patch of wall points (0.1 m grid) seen by each camera,
// and the pole again by every camera (a static object stays in view).
MapUpdate Scene(int k, PointId* next_id) {
  MapUpdate u;
  u.cameras.push_back(CameraAt(static_cast<CameraId>(k), 0.5 * k));
  if (k == 1) {
    MapPoint f;
    f.id = kFloating;
    f.point_in_world = Eigen::Vector3d(5.0, 0.6, 1.3);
    f.seen_by = {0, 1};
    u.points.push_back(f);
    for (int i = 0; i < 10; ++i) {
      MapPoint p;
      p.id = kPoleFirst + i;
      p.point_in_world = Eigen::Vector3d(6.0, -0.8, 0.3 * i);
      p.seen_by = {0, 1};
      u.points.push_back(p);
    }
  }
  if (k >= 1) {
    for (double y = -2.0; y <= 2.0; y += 0.1) {
      for (double z = 0.0; z <= 3.0; z += 0.1) {
        MapPoint p;
        p.id = (*next_id)++;
        // A little jitter so the wall is not a degenerate grid.
        p.point_in_world =
            Eigen::Vector3d(kWallX + 0.01 * std::sin(13.0 * y + 7.0 * z + k), y + 0.013 * k, z);
        p.seen_by = {static_cast<CameraId>(k - 1), static_cast<CameraId>(k)};
        u.points.push_back(p);
      }
    }
  }
  if (k >= 2) {
    for (int i = 0; i < 10; ++i) {
      MapPoint p;
      p.id = (*next_id)++;
      p.point_in_world = Eigen::Vector3d(6.0, -0.8, 0.3 * i + 0.05 + 0.01 * k);
      p.seen_by = {static_cast<CameraId>(k - 1), static_cast<CameraId>(k)};
      u.points.push_back(p);
    }
  }
  return u;
}

TEST(CarverMoving, PointSeenPastIsRemovedStaticOnesStayInvariantsHold) {
  Carver carver(MovingOptions());
  PointId next_id = 100;
  std::vector<PointId> removed;
  for (int k = 0; k < 8; ++k) {
    const CarverStats s = carver.Update(Scene(k, &next_id));
    ASSERT_EQ(s.walk_failures, 0U) << "update " << k;
    ASSERT_EQ(s.cameras_outside_o, 0U) << "update " << k;
    ASSERT_EQ(carver.CheckInvariants(), "") << "update " << k;
    TriangleMesh live;
    carver.ExtractLiveMesh(&live);
    const TopologyReport topo = AnalyzeTopology(live);
    ASSERT_TRUE(topo.IsOrientedManifold()) << "update " << k << ": " << topo.Summary();
    for (const RemovedPoint& p : carver.RemovedAsMoving()) removed.push_back(p.id);
    EXPECT_EQ(s.points_removed_moving, carver.RemovedAsMoving().size());
  }
  // The floating point is gone; nothing of the pole or the wall went.
  EXPECT_NE(std::find(removed.begin(), removed.end(), kFloating), removed.end());
  EXPECT_EQ(removed.size(), 1U);
  EXPECT_EQ(carver.Totals().points_removed_moving, 1U);
  TriangleMesh live;
  carver.ExtractLiveMesh(&live);
  for (const Eigen::Vector3d& v : live.vertices) {
    EXPECT_GT((v - Eigen::Vector3d(5.0, 0.6, 1.3)).norm(), 1e-6);
  }
}

TEST(CarverMoving, OffByDefaultAndOptionsChecked) {
  CarverOptions o;
  EXPECT_FALSE(o.moving_removal_enabled);
  EXPECT_NO_THROW(o.Check());
  auto failing_field = [](const CarverOptions& bad) {
    try {
      bad.Check();
    } catch (const OptionError& e) {
      return e.field();
    }
    return std::string("(none)");
  };
  o.moving_min_cameras = 0;
  EXPECT_EQ(failing_field(o), "moving_min_cameras");
  o = CarverOptions();
  o.moving_max_gap_deg = 180.0;
  EXPECT_EQ(failing_field(o), "moving_max_gap_deg");
  o = CarverOptions();
  o.moving_pass_angle_deg = 0.0;
  EXPECT_EQ(failing_field(o), "moving_pass_angle_deg");
  // Off: the same scene keeps the floating point.
  CarverOptions off = MovingOptions();
  off.moving_removal_enabled = false;
  Carver still(off);
  PointId next_id = 100;
  for (int k = 0; k < 8; ++k) still.Update(Scene(k, &next_id));
  EXPECT_EQ(still.Totals().points_removed_moving, 0U);
}

}  // namespace
}  // namespace edgecarve
