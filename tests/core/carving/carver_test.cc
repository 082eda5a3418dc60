#include "core/carving/carver.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>

#include "core/carving/map_export.h"
#include "core/common/error.h"
#include "core/common/options.h"
#include "core/mesh/mesh_topology.h"
#include "tests/core/carving/carver_test_support.h"
#include "tools/synthetic_drive/synthetic_drive.h"

namespace edgecarve {
namespace {

TEST(CarverOptions, DefaultsValidAndBadValuesNamed) {
  EXPECT_EQ(CheckMessage(CarverOptions()), "");
  CarverOptions o;
  o.w1 = 0.0;
  EXPECT_NE(CheckMessage(o).find("w1"), std::string::npos);
  o = CarverOptions();
  o.retire_distance_m = o.steiner_radius_m;
  EXPECT_NE(CheckMessage(o).find("retire_distance_m"), std::string::npos);
  o = CarverOptions();
  o.steiner_radius_m = o.max_ray_length_m;
  EXPECT_NE(CheckMessage(o).find("steiner_radius_m"), std::string::npos);
  o = CarverOptions();
  o.cone_stop_m = -1.0;
  EXPECT_NE(CheckMessage(o).find("cone_stop_m"), std::string::npos);
  EXPECT_THROW(Carver{o}, InputError);
}

TEST(Carver, SyntheticStreetGivesOrientedManifoldAndExactVotes) {
  Carver carver(testing::SmallCarverOptions());
  SyntheticDrive drive(testing::SmallDrive());
  std::uint64_t received = 0;
  for (int k = 0; k < 40; ++k) {
    const MapUpdate u = drive.Next();
    received += u.points.size();
    const CarverStats s = carver.Update(u);
    EXPECT_EQ(s.walk_failures, 0U);
    EXPECT_EQ(s.cameras_outside_o, 0U) << "update " << k;
    TriangleMesh mesh;
    carver.ExtractLiveMesh(&mesh);
    const TopologyReport topo = AnalyzeTopology(mesh);
    ASSERT_TRUE(topo.IsOrientedManifold()) << "update " << k << ": " << topo.Summary();
    if (k % 10 == 9) {
      ASSERT_EQ(carver.CheckInvariants(), "") << "update " << k;
    }
  }
  const CarverStats t = carver.Totals();
  EXPECT_EQ(t.points_received, received);
  EXPECT_GT(t.points_inserted, received / 2);
  EXPECT_GT(t.o_cells, 100U);
  EXPECT_GT(t.rays_traced, t.points_inserted * 3 / 2);  // most points keep 2 or 3 rays
  // Every point is accounted for.
  EXPECT_EQ(t.points_received, t.points_inserted + t.rejected_cap + t.rejected_locked +
                                   t.rejected_no_rays + t.rejected_duplicate + t.rejected_outside +
                                   t.deferred_dropped + t.pending_points);
  TriangleMesh mesh;
  carver.ExtractLiveMesh(&mesh);
  EXPECT_GT(mesh.triangles.size(), 200U);
  // Road triangles under the path face up (toward the carved street).
  int up = 0;
  int down = 0;
  for (const auto& tri : mesh.triangles) {
    const Eigen::Vector3d& a = mesh.vertices[tri[0]];
    const Eigen::Vector3d n = (mesh.vertices[tri[1]] - a).cross(mesh.vertices[tri[2]] - a);
    const Eigen::Vector3d centroid = (a + mesh.vertices[tri[1]] + mesh.vertices[tri[2]]) / 3.0;
    if (std::abs(centroid.z()) > 0.3 || n.norm() == 0.0 || std::abs(n.normalized().z()) < 0.9) {
      continue;
    }
    (n.z() > 0 ? up : down) += 1;
  }
  EXPECT_GT(up, 10);
  EXPECT_GT(up, 4 * down);
}

TEST(Carver, IchOffGivesTraversalOnlyVotes) {
  CarverOptions o = testing::SmallCarverOptions();
  o.inverse_cone_enabled = false;
  Carver carver(o);
  SyntheticDrive drive(testing::SmallDrive());
  for (int k = 0; k < 15; ++k) carver.Update(drive.Next());
  EXPECT_EQ(carver.CheckInvariants(), "");
  TriangleMesh mesh;
  carver.ExtractLiveMesh(&mesh);
  EXPECT_TRUE(AnalyzeTopology(mesh).IsOrientedManifold());
}

// Without the traversal rule the spreading alone frees cells; stopping the
// cone short of each ray's point frees fewer of them, and the votes stay
// exact (the self check recomputes them with the same stop).
TEST(Carver, ConeStopFreesFewerCellsAndKeepsVotesExact) {
  std::uint64_t o_cells[2] = {0, 0};
  for (int variant = 0; variant < 2; ++variant) {
    CarverOptions o = testing::SmallCarverOptions();
    o.require_traversal = false;
    o.cone_stop_m = variant == 0 ? 0.0 : 3.0;
    Carver carver(o);
    SyntheticDrive drive(testing::SmallDrive());
    for (int k = 0; k < 15; ++k) {
      carver.Update(drive.Next());
      if (k % 5 == 4) {
        ASSERT_EQ(carver.CheckInvariants(), "") << "variant " << variant;
      }
    }
    TriangleMesh mesh;
    carver.ExtractLiveMesh(&mesh);
    EXPECT_TRUE(AnalyzeTopology(mesh).IsOrientedManifold()) << "variant " << variant;
    o_cells[variant] = carver.Totals().o_cells;
  }
  EXPECT_GT(o_cells[1], 100U);
  EXPECT_LT(o_cells[1], o_cells[0]);
}

// A bucket row falling behind the retirement distance frees many vertices
// at once. With a spread of S updates each update removes a 1/S share of
// the waiting ones, so the largest removal shrinks while the backlog still
// drains and the surface stays whole.
TEST(Carver, RetiredVertexRemovalIsSpreadOverUpdates) {
  std::uint64_t largest[2] = {0, 0};
  std::uint64_t removed[2] = {0, 0};
  const int spreads[2] = {1, 4};
  for (int variant = 0; variant < 2; ++variant) {
    CarverOptions o = testing::SmallCarverOptions();
    o.retire_removal_spread = spreads[variant];
    o.exclude_steiner_triangles = false;  // chunks + live surface close up
    InMemorySurfaceSink sink;
    Carver carver(o, &sink);
    SyntheticDrive drive(testing::SmallDrive());
    for (int k = 0; k < 70; ++k) {
      const CarverStats s = carver.Update(drive.Next());
      const std::uint64_t waiting = s.vertices_awaiting_removal + s.vertices_removed;
      // A vertex that stopped being removable goes back to its bucket, so
      // fewer than the quota may go.
      EXPECT_LE(s.vertices_removed, (waiting + spreads[variant] - 1) / spreads[variant])
          << "variant " << variant << " update " << k;
      if (spreads[variant] == 1) {
        EXPECT_EQ(s.vertices_awaiting_removal, 0U) << "update " << k;
      }
      largest[variant] = std::max(largest[variant], s.vertices_removed);
    }
    const CarverStats t = carver.Totals();
    removed[variant] = t.vertices_removed;
    ASSERT_EQ(carver.CheckInvariants(), "") << "variant " << variant;
    TriangleMesh live;
    carver.ExtractLiveMesh(&live);
    std::vector<const TriangleMesh*> parts{&live};
    for (const TriangleMesh& chunk : sink.chunks()) parts.push_back(&chunk);
    const TopologyReport topo = AnalyzeTopology(testing::MergeMeshes(parts));
    EXPECT_TRUE(topo.IsOrientedManifold()) << "variant " << variant << ": " << topo.Summary();
    EXPECT_EQ(topo.boundary_edges, 0U) << "variant " << variant << ": " << topo.Summary();
  }
  EXPECT_GT(removed[0], 300U);
  EXPECT_LT(largest[1], largest[0]);
  EXPECT_GT(removed[1], removed[0] * 8 / 10);
}

// Without bridges shrinking often cannot clear a point's conflict zone, so
// deferral and retries are exercised; with them (the default) the same
// points mostly go in at once.
TEST(Carver, PointsInCarvedSpaceAreShrunkOrDeferredNeverLost) {
  std::uint64_t deferred[2] = {0, 0};
  for (const std::size_t bridge : {std::size_t{0}, CarverOptions().bridge_max_cells}) {
    CarverOptions o = testing::SmallCarverOptions();
    o.bridge_max_cells = bridge;
    Carver carver(o);
    SyntheticDriveOptions d = testing::SmallDrive();
    d.free_space_fraction = 0.15;  // outliers floating in the street
    SyntheticDrive drive(d);
    for (int k = 0; k < 40; ++k) {
      const CarverStats s = carver.Update(drive.Next());
      if (bridge > 0) {
        EXPECT_EQ(s.cameras_outside_o, 0U) << "update " << k;
      }
      TriangleMesh mesh;
      carver.ExtractLiveMesh(&mesh);
      ASSERT_TRUE(AnalyzeTopology(mesh).IsOrientedManifold()) << k;
    }
    EXPECT_EQ(carver.CheckInvariants(), "");
    const CarverStats t = carver.Totals();
    EXPECT_GT(t.cells_removed_from_o, 0U);  // shrinking happened
    EXPECT_EQ(t.points_received, t.points_inserted + t.rejected_cap + t.rejected_locked +
                                     t.rejected_no_rays + t.rejected_duplicate +
                                     t.rejected_outside + t.deferred_dropped + t.pending_points);
    if (bridge == 0) {
      EXPECT_GT(t.points_deferred, 0U);
      EXPECT_GT(t.points_retried, 0U);
      EXPECT_EQ(t.bridged_changes, 0U);
      deferred[0] = t.points_deferred;
    } else {
      EXPECT_GT(t.bridged_changes, 0U);
      deferred[1] = t.points_deferred;
    }
  }
  EXPECT_LT(deferred[1], deferred[0]);
}

// The cell cap is exact: no update, bootstrap included, ends above it, Steiner
// insertions and the insertion that would cross it included; points beyond
// it are counted, and the votes and the manifold stay right.
TEST(Carver, CellCapIsNeverExceeded) {
  // 6: the first tetrahedron's cells (1 finite + 4 infinite) and one more;
  // undoing the next insertion takes the triangulation down a dimension.
  for (const std::uint64_t cap : {std::uint64_t{6}, std::uint64_t{1500}, std::uint64_t{3000}}) {
    CarverOptions o = testing::SmallCarverOptions();
    o.max_cells = cap;
    Carver carver(o);
    SyntheticDrive drive(testing::SmallDrive());
    for (int k = 0; k < 25; ++k) {
      const CarverStats s = carver.Update(drive.Next());
      // s.cells counts finite cells; the cap counts the infinite ones too.
      ASSERT_LE(s.cells, cap) << "update " << k;
      TriangleMesh mesh;
      carver.ExtractLiveMesh(&mesh);
      ASSERT_TRUE(AnalyzeTopology(mesh).IsOrientedManifold()) << k;
    }
    ASSERT_EQ(carver.CheckInvariants(), "") << cap;
    const CarverStats t = carver.Totals();
    EXPECT_GT(t.rejected_cap, 0U) << cap;
    if (cap >= 1500) {
      EXPECT_GT(t.points_inserted, 0U) << cap;
    }
    EXPECT_EQ(t.points_received, t.points_inserted + t.rejected_cap + t.rejected_locked +
                                     t.rejected_no_rays + t.rejected_duplicate +
                                     t.rejected_outside + t.deferred_dropped + t.pending_points);
  }
}

TEST(Carver, RejectsMalformedInput) {
  Carver carver(testing::SmallCarverOptions());
  MapUpdate u;
  MapCamera c;
  c.id = 1;
  u.cameras.push_back(c);
  carver.Update(u);
  EXPECT_THROW(carver.Update(u), InputError);  // same camera id again
  MapUpdate bad;
  MapPoint p;
  p.id = 5;
  p.point_in_world = Eigen::Vector3d(std::nan(""), 0, 0);
  bad.points.push_back(p);
  EXPECT_THROW(carver.Update(bad), InputError);
  MapUpdate unknown;
  p.point_in_world = Eigen::Vector3d(1, 2, 3);
  p.seen_by = {77};
  unknown.points.push_back(p);
  EXPECT_EQ(carver.Update(unknown).rejected_no_rays, 1U);
}

TEST(MapExport, RoundTripIsExact) {
  SyntheticDriveOptions d = testing::SmallDrive();
  d.points_per_keyframe = 30;
  SyntheticDrive drive(d);
  std::vector<MapUpdate> updates;
  for (int k = 0; k < 3; ++k) updates.push_back(drive.Next());
  std::stringstream text;
  WriteMapInputHeader(text);
  for (const MapUpdate& u : updates) WriteMapUpdate(u, text);
  const std::vector<MapUpdate> back = ReadMapInput(text, "memory");
  ASSERT_EQ(back.size(), updates.size());
  for (std::size_t k = 0; k < updates.size(); ++k) {
    ASSERT_EQ(back[k].cameras.size(), updates[k].cameras.size());
    ASSERT_EQ(back[k].points.size(), updates[k].points.size());
    EXPECT_TRUE(back[k].cameras[0].world_from_camera.isApprox(
        updates[k].cameras[0].world_from_camera, 1e-12));
    for (std::size_t i = 0; i < updates[k].points.size(); ++i) {
      EXPECT_EQ(back[k].points[i].id, updates[k].points[i].id);
      EXPECT_EQ(back[k].points[i].point_in_world, updates[k].points[i].point_in_world);
      EXPECT_EQ(back[k].points[i].seen_by, updates[k].points[i].seen_by);
    }
  }
  std::stringstream broken("edgecarve-map-input 1\npoint 1 2 3\n");
  EXPECT_THROW(ReadMapInput(broken, "memory"), InputError);
  std::stringstream no_header("camera 1 0 0 0 0 1 0 0 0\n");
  EXPECT_THROW(ReadMapInput(no_header, "memory"), InputError);
}

// Two points at one position in the same update (ids differ): both have the
// same conflict zone, the second is found to be a duplicate at insertion,
// and every count stays exact.
TEST(Carver, SamePositionTwiceInOneUpdateIsOneVertex) {
  Carver carver(testing::SmallCarverOptions());
  SyntheticDrive drive(testing::SmallDrive());
  for (int k = 0; k < 6; ++k) carver.Update(drive.Next());
  MapUpdate u = drive.Next();
  ASSERT_FALSE(u.points.empty());
  MapPoint twin = u.points.front();
  twin.id = 1'000'000'000;
  u.points.push_back(twin);
  const CarverStats s = carver.Update(u);
  EXPECT_GE(s.rejected_duplicate, 1U);
  EXPECT_EQ(carver.CheckInvariants(), "");
  TriangleMesh mesh;
  carver.ExtractLiveMesh(&mesh);
  EXPECT_TRUE(AnalyzeTopology(mesh).IsOrientedManifold());
}

}  // namespace
}  // namespace edgecarve
