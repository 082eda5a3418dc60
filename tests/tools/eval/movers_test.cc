// Mover figures (tools/eval/movers.h): box geometry, the first-view-ray
// rule for points, the past-position area, and the movers.txt reader.
#include "tools/eval/movers.h"

#include <gtest/gtest.h>

#include <fstream>

#include "core/common/error.h"
#include "tests/common/test_support.h"

namespace edgecarve::eval {
namespace {

MoverBox Box(std::size_t frame, double x) {
  MoverBox b;
  b.frame = frame;
  b.time_ns = static_cast<TimestampNs>(frame) * 100;
  b.id = 0;
  b.kind = "car";
  b.center = Eigen::Vector3d(x, 0.0, 0.7);
  b.yaw_rad = 0.0;
  b.size = Eigen::Vector3d(4.0, 2.0, 1.4);
  return b;
}

// A square of side `side` in the plane z = height, centred at (x, y).
void AddSquare(TriangleMesh* mesh, double x, double y, double height, double side) {
  const auto base = static_cast<std::uint32_t>(mesh->vertices.size());
  const double h = 0.5 * side;
  mesh->vertices.push_back({x - h, y - h, height});
  mesh->vertices.push_back({x + h, y - h, height});
  mesh->vertices.push_back({x + h, y + h, height});
  mesh->vertices.push_back({x - h, y + h, height});
  mesh->triangles.push_back({base, base + 1, base + 2});
  mesh->triangles.push_back({base, base + 2, base + 3});
}

TEST(Movers, BoxDistanceAndRay) {
  MoverBox b = Box(0, 10.0);
  b.yaw_rad = 0.5 * 3.14159265358979323846;  // forward = +y: 2 m along x, 4 m along y
  EXPECT_DOUBLE_EQ(b.Distance(Eigen::Vector3d(10.0, 0.0, 0.7)), 0.0);
  EXPECT_NEAR(b.Distance(Eigen::Vector3d(12.0, 0.0, 0.7)), 1.0, 1e-9);
  EXPECT_NEAR(b.Distance(Eigen::Vector3d(10.0, 3.0, 0.7)), 1.0, 1e-9);
  const Eigen::Vector3d origin(0.0, 0.0, 1.0);
  EXPECT_TRUE(b.RayHits(origin, Eigen::Vector3d(1.0, 0.0, 0.0), 0.0));
  // The ray counts beyond its end point too (a mover's point lies short of it).
  EXPECT_TRUE(b.RayHits(origin, Eigen::Vector3d(5.0, 0.0, 0.0), 0.0));
  EXPECT_FALSE(b.RayHits(origin, Eigen::Vector3d(-1.0, 0.0, 0.0), 0.0));
  EXPECT_FALSE(b.RayHits(origin, Eigen::Vector3d(1.0, 0.3, 0.0), 0.0));
  EXPECT_TRUE(b.RayHits(origin, Eigen::Vector3d(1.0, 0.0, 0.0), 0.1));
}

TEST(Movers, PointsOnMoversAndPastArea) {
  // The car drives from x = 10 (frame 0) to x = 30 (frame 2).
  const std::vector<MoverBox> boxes = {Box(0, 10.0), Box(1, 20.0), Box(2, 30.0)};
  MapUpdate u;
  MapCamera cam;
  cam.id = 0;
  cam.time_ns = 0;
  cam.world_from_camera = Rigid3d::Identity();
  cam.world_from_camera.translation() = Eigen::Vector3d(0.0, 0.0, 1.0);
  u.cameras.push_back(cam);
  MapPoint ghost;  // seen on the car at frame 0, triangulated short of it
  ghost.id = 7;
  ghost.point_in_world = Eigen::Vector3d(5.0, 0.0, 0.9);
  ghost.seen_by = {0};
  MapPoint wall;  // beside the car's path
  wall.id = 8;
  wall.point_in_world = Eigen::Vector3d(10.0, 6.0, 1.0);
  wall.seen_by = {0};
  u.points = {ghost, wall};
  // Mesh: a sheet where the car was at frame 1 (past), one where it is at
  // the end (frame 2), one far away; and the two points as vertices.
  TriangleMesh mesh;
  AddSquare(&mesh, 20.0, 0.0, 1.0, 2.0);
  AddSquare(&mesh, 30.0, 0.0, 1.0, 2.0);
  AddSquare(&mesh, 0.0, 20.0, 1.0, 2.0);
  mesh.vertices.push_back(ghost.point_in_world);
  mesh.vertices.push_back(wall.point_in_world);
  MoverOptions options;
  options.samples_per_m2 = 400.0;
  const std::vector<PointId> removed = {7, 99};
  const MoversReport r = MoverFigures(boxes, 0, 3, mesh, {u}, nullptr, options, &removed);
  EXPECT_EQ(r.movers, 1U);
  EXPECT_EQ(r.boxes, 3U);
  EXPECT_EQ(r.map_points, 2U);
  EXPECT_EQ(r.map_points_on_movers, 1U);
  EXPECT_EQ(r.mesh_points, 2U);
  EXPECT_EQ(r.mesh_points_on_movers, 1U);
  ASSERT_EQ(r.mesh_point_ids_on_movers.size(), 1U);
  EXPECT_EQ(r.mesh_point_ids_on_movers[0], 7U);
  ASSERT_EQ(r.mesh_points_by_mover.size(), 1U);
  EXPECT_EQ(r.mesh_points_by_mover[0].id, boxes[0].id);
  EXPECT_EQ(r.mesh_points_by_mover[0].kind, boxes[0].kind);
  EXPECT_EQ(r.mesh_points_by_mover[0].mesh_points, 1U);
  EXPECT_EQ(r.removed, 2U);
  EXPECT_EQ(r.removed_on_movers, 1U);
  EXPECT_EQ(r.removed_unknown, 1U);
  EXPECT_NEAR(r.past_area_m2, 4.0, 0.1);
  EXPECT_NEAR(r.end_area_m2, 4.0, 0.1);
  // A static surface right there takes the area away (clearance); the
  // ghost point is far from any of its triangles and still counts.
  const MoversReport s = MoverFigures(boxes, 0, 3, mesh, {u}, &mesh, options);
  EXPECT_NEAR(s.past_area_m2, 0.0, 1e-9);
  EXPECT_EQ(s.map_points_on_movers, 1U);
  TriangleMesh ground;  // a static surface through the ghost point
  AddSquare(&ground, 5.0, 0.0, 0.9, 2.0);
  const MoversReport g = MoverFigures(boxes, 0, 3, mesh, {u}, &ground, options);
  EXPECT_EQ(g.map_points_on_movers, 0U);
}

TEST(Movers, ReaderAcceptsTheSimFormatAndNamesBadLines) {
  testing::TempDir dir;
  const auto path = dir.path() / "movers.txt";
  {
    std::ofstream out(path);
    out << "# edgecarve-sim movers 1\n"
           "3 1773482400300000000 4 pedestrian 1 2 3 0.5 0.3 0.5 1.76\n";
  }
  const std::vector<MoverBox> boxes = ReadMovers(path);
  ASSERT_EQ(boxes.size(), 1U);
  EXPECT_EQ(boxes[0].frame, 3U);
  EXPECT_EQ(boxes[0].time_ns, 1773482400300000000LL);
  EXPECT_EQ(boxes[0].kind, "pedestrian");
  EXPECT_DOUBLE_EQ(boxes[0].size.z(), 1.76);
  {
    std::ofstream out(path, std::ios::app);
    out << "4 1 4 car 1 2 3\n";
  }
  try {
    ReadMovers(path);
    FAIL() << "a short line was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("movers.txt:3"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace edgecarve::eval
