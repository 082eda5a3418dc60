// In-process checks of the simulator's building blocks: path continuity,
// frames and rig, mesh orientation, the streamed PLY, the rasteriser's
// pixel placement.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "core/mesh/ply.h"
#include "tests/common/test_support.h"
#include "tools/sim/gt_mesh_writer.h"
#include "tools/sim/materials.h"
#include "tools/sim/path.h"
#include "tools/sim/renderer.h"
#include "tools/sim/rig.h"
#include "tools/sim/tile_generator.h"
#include "tools/sim/trajectory.h"

namespace edgecarve::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(SimPath, ContinuousAtSegmentBoundariesForEveryShape) {
  for (const PathShape shape :
       {PathShape::kStraight, PathShape::kCurves, PathShape::kSBends, PathShape::kJunctionTurns}) {
    Path path(shape, 7, 0.3, 20.0);
    std::vector<double> cuts;
    path.BoundariesBetween(0.0, 2000.0, &cuts);
    for (const double s : cuts) {
      const PathPoint before = path.At(s - 1e-7), after = path.At(s + 1e-7);
      EXPECT_LT((before.position - after.position).norm(), 1e-5)
          << PathShapeName(shape) << " s=" << s;
      EXPECT_LT(std::abs(before.heading - after.heading), 1e-6) << PathShapeName(shape);
    }
    // Arc length is the parameter: 1 m steps move 1 m (chords of big radii).
    const PathPoint a = path.At(500.0), b = path.At(500.01);
    EXPECT_NEAR((b.position - a.position).norm(), 0.01, 1e-6);
  }
}

TEST(SimPath, JunctionTurnsAreNinetyDegrees) {
  Path path(PathShape::kJunctionTurns, 3, 0.0, 20.0);
  // The first turn starts at 40 m and is a quarter circle of radius 20 m.
  const double end = 40.0 + 20.0 * kPi / 2.0;
  EXPECT_NEAR(path.At(end + 1.0).heading - path.At(39.0).heading, kPi / 2.0, 1e-9);
  EXPECT_NEAR(path.At(end).position.x(), 60.0, 1e-9);
  EXPECT_NEAR(path.At(end).position.y(), 20.0, 1e-9);
}

TEST(SimFrames, ReaderFrameEqualsSceneFrameToNanometres) {
  SimOptions options;
  Path path(options.path, 1, 0.0, 20.0);
  const Rig rig = MakeRig(options.intrinsics, options.camera_height_m);
  Trajectory trajectory(options, &path, rig.imu_height_m);
  double worst = 0.0;
  for (const double x : {-10000.0, -300.0, 0.0, 50.0, 2000.0, 10000.0}) {
    for (const double y : {-10000.0, -40.0, 0.0, 700.0, 10000.0}) {
      for (const double z : {-rig.imu_height_m, 0.0, 25.0}) {
        const Eigen::Vector3d p(x, y, z);
        worst = std::max(worst, (trajectory.ReaderFromWorld(p) - p).norm());
      }
    }
  }
  EXPECT_LT(worst, 1e-6);
}

TEST(SimRig, CameraSitsAtTheRequestedHeightAndLooksForward) {
  const SimOptions options;
  const Rig rig = MakeRig(options.intrinsics, 1.65);
  const Rigid3d imu_from_camera = rig.ImuFromCamera();
  EXPECT_NEAR(rig.imu_height_m + imu_from_camera.translation().z(), 1.65, 1e-12);
  const Eigen::Vector3d optical_axis = imu_from_camera.linear() * Eigen::Vector3d::UnitZ();
  EXPECT_GT(optical_axis.x(), 0.999);  // forward, within ~2.5 degrees
  EXPECT_TRUE(IsValidRigid(imu_from_camera));
  // The calibration text holds exactly the doubles of the rig.
  EXPECT_NE(CalibCamToCamText(rig).find("P_rect_00: " + FormatExact(rig.intrinsics.fx)),
            std::string::npos);
  EXPECT_NE(CalibCamToCamText(rig).find("R_rect_00: "), std::string::npos);
  EXPECT_NE(CalibCamToCamText(rig).find("S_rect_00: "), std::string::npos);
}

TEST(SimOxts, RecordsRoundTripThroughTheirText) {
  OxtsRecord r;
  r.lat_deg = 48.137154000000012;
  r.lon_deg = 11.576124123456789;
  r.alt_m = 519.89834949940951;
  r.yaw = -2.9301818443449;
  r.wz = 1.2345678901234567e-9;
  r.numsats = 11;
  const OxtsRecord back = PrintedOxts(r);
  EXPECT_EQ(back.lat_deg, r.lat_deg);
  EXPECT_EQ(back.lon_deg, r.lon_deg);
  EXPECT_EQ(back.alt_m, r.alt_m);
  EXPECT_EQ(back.yaw, r.yaw);
  EXPECT_EQ(back.wz, r.wz);
  std::istringstream fields(FormatOxts(r));
  int count = 0;
  std::string token;
  while (fields >> token) ++count;
  EXPECT_EQ(count, 30);
}

TEST(SimScene, TilesAreDeterministicAndOrientedTowardFreeSpace) {
  auto generate = [](std::uint64_t seed) {
    Path path(PathShape::kCurves, seed, 0.0, 20.0);
    TileGenerator generator(&path, seed, 50.0, -0.9, -1);
    std::vector<SceneTile> tiles(3);
    for (SceneTile& tile : tiles) generator.Next(&tile);
    return tiles;
  };
  const std::vector<SceneTile> a = generate(5), b = generate(5), c = generate(6);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].mesh.vertices.size(), b[i].mesh.vertices.size());
    for (std::size_t v = 0; v < a[i].mesh.vertices.size(); ++v) {
      ASSERT_EQ(a[i].mesh.vertices[v], b[i].mesh.vertices[v]);
    }
  }
  EXPECT_NE(a[1].mesh.vertices.size(), c[1].mesh.vertices.size());
  // Horizontal surfaces at road and sidewalk level all face up.
  int up = 0, wrong = 0;
  for (const SceneTile& tile : a) {
    for (const SceneTriangle& t : tile.mesh.triangles) {
      const Eigen::Vector3d& p0 = tile.mesh.vertices[t.v[0]];
      const Eigen::Vector3d n =
          (tile.mesh.vertices[t.v[1]] - p0).cross(tile.mesh.vertices[t.v[2]] - p0).normalized();
      bool ground_level = true;
      for (const std::uint32_t v : t.v) {
        const double z = tile.mesh.vertices[v].z();
        ground_level =
            ground_level && (std::abs(z + 0.9) < 1e-9 || std::abs(z + 0.9 - 0.12) < 1e-9);
      }
      if (ground_level && std::abs(n.z()) > 0.99) {
        n.z() > 0 ? ++up : ++wrong;
      }
    }
  }
  EXPECT_GT(up, 100);
  EXPECT_EQ(wrong, 0);
}

TEST(SimGtMesh, StreamedFileEqualsWritePlyOfTheWholeMesh) {
  testing::TempDir dir;
  Path path(PathShape::kSBends, 9, 0.0, 20.0);
  TileGenerator generator(&path, 9, 50.0, -0.9, 0);
  PlyMetadata metadata;
  metadata.origin = GeoOrigin{48.1, 11.5, 520.0, true};
  metadata.extra_comments = {"test"};
  TriangleMesh whole;
  {
    GtMeshWriter writer(dir / "gt.ply", metadata);
    for (int i = 0; i < 3; ++i) {
      SceneTile tile;
      generator.Next(&tile);
      writer.Add(tile.mesh);
      const auto base = static_cast<std::uint32_t>(whole.vertices.size());
      for (const auto& v : tile.mesh.vertices) whole.vertices.push_back(v);
      for (const auto& t : tile.mesh.triangles) {
        whole.triangles.push_back({base + t.v[0], base + t.v[1], base + t.v[2]});
      }
    }
    writer.Finish();
  }
  std::ifstream in(dir / "gt.ply", std::ios::binary);
  const std::string streamed((std::istreambuf_iterator<char>(in)),
                             std::istreambuf_iterator<char>());
  EXPECT_EQ(streamed, EncodePly(whole, metadata));
  const TriangleMesh back = ReadPlyFile(dir / "gt.ply");
  EXPECT_EQ(back.triangles.size(), whole.triangles.size());
  EXPECT_FALSE(std::filesystem::exists(dir / "gt.ply.vertices.tmp"));
}

TEST(SimRenderer, EdgesLandWhereTheCameraModelProjectsThem) {
  // A bright wall facing the camera, its left edge at a fractional pixel.
  const PinholeIntrinsics k{700.0, 700.0, 320.3, 240.7, 640, 480};
  SceneMesh mesh;
  Material white;
  white.albedo = 1.0f;
  const std::uint32_t m = mesh.AddMaterial(white);
  mesh.BeginPart();
  // Camera frame = world frame here; the wall is at z = 10 facing -z.
  const double left_x = 0.123;
  mesh.AddRect(Eigen::Vector3d(left_x + 5.0, -3.0, 10.0), Eigen::Vector3d(-5.0, 0, 0),
               Eigen::Vector3d(0, 6.0, 0), m);
  mesh.EndPart();
  Renderer renderer(k, 4);
  std::vector<float> image;
  renderer.Render({&mesh}, Rigid3d::Identity(), 1.0f, &image);
  const double edge_u = k.fx * left_x / 10.0 + k.cx;  // 328.91
  const int row = 240;
  for (int x = 300; x < 360; ++x) {
    const bool on_wall = renderer.HitAt(x, row).mesh == 0;
    if (x + 0.5 < edge_u) {
      EXPECT_FALSE(on_wall) << x;
    } else if (x - 0.5 > edge_u) {
      EXPECT_TRUE(on_wall) << x;
    }
  }
  // The pixel straddling the edge is a coverage-weighted blend.
  const float sky = image[row * 640 + 300], wall = image[row * 640 + 340];
  const float mixed = image[row * 640 + static_cast<int>(std::lround(edge_u))];
  EXPECT_GT(std::abs(mixed - sky), 0.1f * std::abs(wall - sky));
  EXPECT_GT(std::abs(mixed - wall), 0.1f * std::abs(wall - sky));
  // The surface point behind a pixel lies on the wall plane.
  const auto point = renderer.SurfacePointInCamera(400, 200);
  ASSERT_TRUE(point.has_value());
  EXPECT_NEAR(point->z(), 10.0, 1e-9);
}

}  // namespace
}  // namespace edgecarve::sim
