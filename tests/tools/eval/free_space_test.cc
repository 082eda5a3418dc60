#include "tools/eval/free_space.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "tests/tools/eval/test_meshes.h"

namespace edgecarve::eval {
namespace {

void Append(TriangleMesh& mesh, const TriangleMesh& part) {
  const auto base = static_cast<std::uint32_t>(mesh.vertices.size());
  mesh.vertices.insert(mesh.vertices.end(), part.vertices.begin(), part.vertices.end());
  for (auto t : part.triangles) mesh.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
}

// A forward camera whose frame is the world frame moved by `z` metres along
// its optical axis (x right, y down, z forward), KITTI-like intrinsics.
CameraView ForwardCamera(std::size_t frame, double z) {
  CameraView view;
  view.frame = frame;
  view.world_from_camera.translation() = Eigen::Vector3d(0, 0, z);
  view.camera_from_world = view.world_from_camera.inverse();
  return view;
}
PinholeIntrinsics KittiLike() { return {721.5, 721.5, 609.6, 172.9, 1242, 375}; }

// Returns on the plane z = wall_z, on a regular grid wider than the view.
LaserScan WallScan(const Eigen::Vector3d& centre, double wall_z) {
  LaserScan scan;
  scan.centre_in_world = centre;
  for (double x = -30.0; x <= 30.0; x += 0.25) {
    for (double y = -8.0; y <= 8.0; y += 0.25) scan.points_in_world.emplace_back(x, y, wall_z);
  }
  return scan;
}

TEST(FreeSpaceRays, ClassificationAtTheBandEdges) {
  EXPECT_EQ(ClassifyRay(std::nullopt, 10.0, 0.5), RayClass::kBeyond);
  EXPECT_EQ(ClassifyRay(9.0, 10.0, 0.5), RayClass::kBlocked);
  EXPECT_EQ(ClassifyRay(9.5, 10.0, 0.5), RayClass::kAgree);  // exactly tau before: agree
  EXPECT_EQ(ClassifyRay(10.0, 10.0, 0.5), RayClass::kAgree);
  EXPECT_EQ(ClassifyRay(10.5, 10.0, 0.5), RayClass::kAgree);
  EXPECT_EQ(ClassifyRay(10.6, 10.0, 0.5), RayClass::kBeyond);
  EXPECT_EQ(ClassifyRay(0.0, 10.0, 0.5), RayClass::kBlocked);
}

TEST(FreeSpaceRays, FirstHitOnAHandMadeMesh) {
  // Two unit squares facing the origin at z = 5 and z = 10, and a
  // degenerate triangle that no ray may hit.
  TriangleMesh mesh = testing::Square(0, 1, 0, 1, 5.0, 1);
  Append(mesh, testing::Square(0, 1, 0, 1, 10.0, 1));
  const auto degenerate = static_cast<std::uint32_t>(mesh.vertices.size());
  mesh.vertices.push_back({-1, -1, 1});
  mesh.vertices.push_back({-1, -1, 2});
  mesh.vertices.push_back({-1, -1, 3});
  mesh.triangles.push_back({degenerate, degenerate + 1, degenerate + 2});
  const MeshRayCaster caster(mesh);

  const Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  auto hit = caster.FirstHit(origin, {0.1, 0.15, 1.0});
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance_m, 5.0 * std::sqrt(1.0 + 0.01 + 0.0225), 1e-12);
  EXPECT_LT(hit->triangle, 2U);  // the nearer square's triangles are 0 and 1
  EXPECT_NEAR(hit->point.z(), 5.0, 1e-12);
  // The ray goes on past the point it was aimed at: the target lies before
  // the first square here.
  hit = caster.FirstHit(origin, {0.02, 0.03, 0.2});
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->point.z(), 5.0, 1e-12);
  // From between the squares, the far one; through no square, nothing.
  hit = caster.FirstHit({0.5, 0.5, 7.0}, {0.5, 0.5, 8.0});
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance_m, 3.0, 1e-12);
  EXPECT_GE(hit->triangle, 2U);
  EXPECT_FALSE(caster.FirstHit(origin, {-0.1, 0.2, 1.0}));
  EXPECT_FALSE(caster.FirstHit({0.5, 0.5, 12.0}, {0.5, 0.5, 13.0}));  // away from both
  // Along the degenerate triangle's line: it is not there.
  EXPECT_FALSE(caster.FirstHit({-1, -1, 0}, {-1, -1, 1.5}));
  // Through the shared diagonal of the near square's triangles.
  hit = caster.FirstHit(origin, {0.5, 0.5, 5.0});
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance_m, std::sqrt(25.5), 1e-12);
  // In the plane of the near square, entering at its edge x = 0.
  hit = caster.FirstHit({-2, 0.5, 5}, {-1, 0.5, 5});
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance_m, 2.0, 1e-12);
  EXPECT_FALSE(caster.FirstHit(origin, origin));

  TriangleMesh bad = mesh;
  bad.triangles.push_back({0, 1, 99});
  EXPECT_THROW(MeshRayCaster{bad}, std::invalid_argument);
  EXPECT_FALSE(MeshRayCaster(TriangleMesh{}).FirstHit(origin, {0, 0, 1}));
}

TEST(FreeSpaceRays, WallAtTheReturnsAgreesAndASheetBlocksExactlyItsRays) {
  const std::vector<CameraView> views = {ForwardCamera(7, 0.0), ForwardCamera(8, 1.0)};
  // The laser 0.27 m behind and 0.08 m above the camera, as on KITTI.
  const Eigen::Vector3d offset(0.0, -0.08, -0.27);
  auto scan = [&](std::size_t i) {
    return WallScan(views[i].world_from_camera.translation() + offset, 20.0);
  };
  FreeSpaceOptions options;
  const TriangleMesh wall = testing::Square(-40, 40, -10, 10, 20.0, 4);
  const MeshRayCaster wall_caster(wall);
  const LaserRayTests on_wall = LaserFreeSpace(views, KittiLike(), scan, wall_caster, options);
  ASSERT_GT(on_wall.laser.overall.rays(), 1000U);
  EXPECT_EQ(on_wall.laser.overall.blocked, 0U);
  EXPECT_EQ(on_wall.laser.overall.beyond, 0U);
  EXPECT_EQ(on_wall.camera.overall.agree, on_wall.camera.overall.rays());
  EXPECT_EQ(on_wall.laser.overall.rays(), on_wall.rays.size());
  ASSERT_EQ(on_wall.laser.per_frame.size(), 2U);
  EXPECT_EQ(on_wall.laser.per_frame[1].frame, 8U);
  // Returns between 19 and 29 m from the camera: bands 10-20 and 20-30 m.
  EXPECT_EQ(on_wall.laser.bands[0].rays(), 0U);
  EXPECT_GT(on_wall.laser.bands[1].rays(), 0U);
  EXPECT_GT(on_wall.laser.bands[2].rays(), 0U);
  // Depth along the optical axis: 20 m from the first camera, 19 m from the
  // second.
  EXPECT_EQ(on_wall.laser.depth_bands[2].rays(), on_wall.laser.per_frame[0].counts.rays());
  EXPECT_EQ(on_wall.laser.depth_bands[1].rays(), on_wall.laser.per_frame[1].counts.rays());

  // A wall further back: every ray ends before the mesh.
  const TriangleMesh far_wall = testing::Square(-40, 40, -10, 10, 21.0, 4);
  const MeshRayCaster far_caster(far_wall);
  const LaserRayTests far = LaserFreeSpace(views, KittiLike(), scan, far_caster, options);
  EXPECT_EQ(far.laser.overall.beyond, far.laser.overall.rays());
  EXPECT_EQ(far.camera.overall.beyond, far.camera.overall.rays());

  // A 2 m x 1 m sheet 8 m ahead of the first camera: blocked are exactly
  // the rays that cross it (counted here by intersecting each ray with its
  // plane), per sensor. Its edges are off the returns' grid, so no ray
  // grazes an edge.
  TriangleMesh with_sheet = wall;
  Append(with_sheet, testing::Square(-1.01, 1.01, -0.51, 0.49, 8.0, 2));
  const MeshRayCaster sheet_caster(with_sheet);
  const LaserRayTests sheet = LaserFreeSpace(views, KittiLike(), scan, sheet_caster, options);
  std::size_t laser_expected = 0;
  std::size_t camera_expected = 0;
  for (std::size_t i = 0; i < views.size(); ++i) {
    const LaserScan s = scan(i);
    const Eigen::Vector3d camera = views[i].world_from_camera.translation();
    for (const Eigen::Vector3d& p : s.points_in_world) {
      const Eigen::Vector3d q = views[i].camera_from_world * p;
      const auto pixel = KittiLike().Project(q);
      if (q.norm() > 30.0 || !pixel || !KittiLike().Contains(*pixel)) continue;
      auto crosses = [&](const Eigen::Vector3d& from) {
        const double t = (8.0 - from.z()) / (p.z() - from.z());
        const Eigen::Vector3d x = from + t * (p - from);
        return std::abs(x.x()) <= 1.01 && x.y() >= -0.51 && x.y() <= 0.49;
      };
      laser_expected += crosses(s.centre_in_world) ? 1 : 0;
      camera_expected += crosses(camera) ? 1 : 0;
    }
  }
  ASSERT_GT(laser_expected, 100U);
  EXPECT_EQ(sheet.laser.overall.blocked, laser_expected);
  EXPECT_EQ(sheet.camera.overall.blocked, camera_expected);
  EXPECT_EQ(sheet.laser.overall.rays(), on_wall.laser.overall.rays());
  // The nearer camera sees the sheet larger: it is the worst frame.
  ASSERT_EQ(sheet.laser.worst.size(), 2U);
  EXPECT_EQ(sheet.laser.per_frame[sheet.laser.worst[0]].frame, 8U);
  EXPECT_GT(sheet.laser.per_frame[1].counts.BlockedShare(),
            sheet.laser.per_frame[0].counts.BlockedShare());
  // The blocked rays' first hits are on the sheet.
  for (const LaserRay& ray : sheet.rays) {
    if (ray.laser == RayClass::kBlocked) {
      ASSERT_NEAR(ray.laser_hit.z(), 8.0F, 1e-4F);
    }
  }

  // Every second return only.
  options.ray_stride = 2;
  const LaserRayTests half = LaserFreeSpace(views, KittiLike(), scan, sheet_caster, options);
  EXPECT_NEAR(static_cast<double>(half.laser.overall.rays()), on_wall.laser.overall.rays() / 2.0,
              2.0);
}

TEST(FreeSpaceRays, BlockedRaysSplitByTheirHitsDistanceToTheTruth) {
  const std::vector<CameraView> views = {ForwardCamera(7, 0.0), ForwardCamera(8, 1.0)};
  auto scan = [&](std::size_t i) {
    return WallScan(views[i].world_from_camera.translation(), 20.0);
  };
  const FreeSpaceOptions options;
  auto to_wall = [](const Eigen::Vector3d& p) { return std::abs(p.z() - 20.0); };
  // A sheet 0.7 m in front of the wall blocks its rays (tau 0.5 m) but lies
  // within 1 m of the truth; a sheet at 8 m lies 12 m off it.
  TriangleMesh mesh = testing::Square(-40, 40, -10, 10, 20.0, 4);
  Append(mesh, testing::Square(-1.01, 1.01, -0.51, 0.49, 19.3, 2));
  const LaserRayTests near = LaserFreeSpace(views, KittiLike(), scan, MeshRayCaster(mesh), options);
  ASSERT_GT(near.laser.overall.blocked, 50U);
  const OffSurfaceReport grazing = BlockedOffSurface(near, views, to_wall, 1.0, 2);
  EXPECT_EQ(grazing.rays, near.rays.size());
  EXPECT_EQ(grazing.blocked, near.laser.overall.blocked);
  EXPECT_EQ(grazing.off_surface, 0U);
  EXPECT_EQ(grazing.Share(), 0.0);
  // With a 0.5 m distance the same hits are off the surface.
  EXPECT_EQ(BlockedOffSurface(near, views, to_wall, 0.5, 2).off_surface, grazing.blocked);

  // Beside the near sheet's rays, so that both sheets block some.
  Append(mesh, testing::Square(2.01, 4.01, -0.51, 0.49, 8.0, 2));
  const LaserRayTests far = LaserFreeSpace(views, KittiLike(), scan, MeshRayCaster(mesh), options);
  const OffSurfaceReport wall = BlockedOffSurface(far, views, to_wall, 1.0, 1);
  EXPECT_GT(wall.off_surface, 0U);
  EXPECT_LT(wall.off_surface, wall.blocked);
  EXPECT_DOUBLE_EQ(wall.ShareOfBlocked(), static_cast<double>(wall.off_surface) / wall.blocked);
  // The nearer camera sees the near sheet larger.
  EXPECT_EQ(wall.worst_frame, 8U);
  EXPECT_GT(wall.worst_share, wall.Share());
}

TEST(FreeSpaceRays, ExactSurfaceRaysOnAPixelGrid) {
  const std::vector<CameraView> views = {ForwardCamera(0, 0.0)};
  const TriangleMesh wall = testing::Square(-40, 40, -10, 10, 20.0, 4);
  FreeSpaceOptions options;
  options.gt_pixel_step = 8;
  const MeshRayCaster wall_caster(wall);
  const RayTestReport same = SurfaceFreeSpace(wall, KittiLike(), views, wall_caster, options);
  // Every 8th pixel of 1242 x 375 that sees the wall within 30 m.
  ASSERT_GT(same.overall.rays(), 3000U);
  EXPECT_EQ(same.overall.agree, same.overall.rays());

  TriangleMesh with_sheet = wall;
  Append(with_sheet, testing::Square(-1.01, 1.01, -0.51, 0.49, 8.0, 2));
  const MeshRayCaster sheet_caster(with_sheet);
  const RayTestReport sheet = SurfaceFreeSpace(wall, KittiLike(), views, sheet_caster, options);
  // The pixels whose rays cross the sheet, counted on the same grid.
  std::size_t expected = 0;
  const PinholeIntrinsics k = KittiLike();
  for (int v = 0; v < k.height; v += 8) {
    for (int u = 0; u < k.width; u += 8) {
      const double x = (u - k.cx) / k.fx * 8.0;
      const double y = (v - k.cy) / k.fy * 8.0;
      if (std::abs(x) <= 1.01 && y >= -0.51 && y <= 0.49) ++expected;
    }
  }
  ASSERT_GT(expected, 50U);
  EXPECT_EQ(sheet.overall.blocked, expected);
  EXPECT_EQ(sheet.overall.rays(), same.overall.rays());
}

TEST(FreeSpaceCorridor, SheetsInsideTheSweptBoxHaveTheirExactArea) {
  // Camera poses 1 m apart along z from 0 to 10: the union of the boxes is
  // x in [-0.9, 0.9], y in [0, 1.4], z in [-3, 11].
  std::vector<Rigid3d> poses;
  for (int k = 0; k <= 10; ++k) poses.push_back(ForwardCamera(0, k).world_from_camera);
  const BodyBox box = BodyBox::ForCameraHeight(1.65);
  EXPECT_DOUBLE_EQ(box.y_max, 1.40);

  // A sheet across the road at z = 5.3, x in [-2, 2], y in [-1, 1]: inside
  // are x in [-0.9, 0.9] and y in [0, 1], 1.8 m^2.
  const TriangleMesh across = testing::Square(-2, 2, -1, 1, 5.3, 3);
  CorridorReport r = DrivenCorridor(across, poses, box);
  EXPECT_NEAR(r.area_m2, 1.8, 1e-9);
  // Of its 3 x 3 cells (x edges -2, -2/3, 2/3, 2; y edges -1, -1/3, 1/3,
  // 1), the rows from y = -1/3 reach y >= 0; of the cell x >= 2/3, y <= 1/3
  // only the triangle above its diagonal comes within |x| <= 0.9 there.
  EXPECT_EQ(r.triangles, 11U);

  // A floor at y = 1.2 along the whole sweep, x in [-0.5, 0.5], z in
  // [0, 20], cells of 1 m: inside are z in [0, 11]; eleven boxes overlap
  // and count it once.
  TriangleMesh floor = testing::Square(-0.5, 0.5, 0, 20, 0.0, 20);
  for (auto& v : floor.vertices) v = Eigen::Vector3d(v.x(), 1.2, v.y());
  r = DrivenCorridor(floor, poses, box);
  EXPECT_NEAR(r.area_m2, 11.0, 1e-9);
  // 20 x 20 cells, rows 1 m long in z: the rows z in [0, 1] ... [10, 11]
  // inside, and the row from z = 11 touching the last box's face.
  EXPECT_EQ(r.triangles, 12U * 2U * 20U);
  // The same floor 0.3 m lower, below the box (0.1 m above the road): none.
  for (auto& v : floor.vertices) v.y() = 1.5;
  r = DrivenCorridor(floor, poses, box);
  EXPECT_EQ(r.area_m2, 0.0);
  EXPECT_EQ(r.triangles, 0U);

  // A triangle wholly inside one box counts whole, with no splitting.
  TriangleMesh small;
  small.vertices = {{-0.5, 0.5, 3.0}, {0.5, 0.5, 3.0}, {0.0, 1.0, 3.5}};
  small.triangles = {{0, 1, 2}};
  r = DrivenCorridor(small, poses, box);
  EXPECT_NEAR(r.area_m2,
              0.5 * (Eigen::Vector3d(1, 0, 0).cross(Eigen::Vector3d(0.5, 0.5, 0.5))).norm(), 1e-12);

  BodyBox wrong;
  wrong.x_min = 1.0;
  EXPECT_FALSE(wrong.Check().empty());
  EXPECT_THROW(DrivenCorridor(small, poses, wrong), std::invalid_argument);
}

TEST(FreeSpaceCorridor, CameraHeightFromTheRoadAhead) {
  const std::vector<CameraView> views = {ForwardCamera(0, 0.0), ForwardCamera(1, 1.0)};
  auto scan = [&](std::size_t i) {
    LaserScan s;
    const double z0 = views[i].world_from_camera.translation().z();
    for (double x = -3; x <= 3; x += 0.1) {
      for (double z = 2; z <= 20; z += 0.2) s.points_in_world.emplace_back(x, 1.65, z0 + z);
    }
    // A car ahead: returns on its back, 0.3 to 1.2 m above the road.
    for (double y = 0.45; y <= 1.35; y += 0.05) s.points_in_world.emplace_back(0.0, y, z0 + 6.0);
    return s;
  };
  const auto height = EstimateCameraHeight(views, scan);
  ASSERT_TRUE(height);
  EXPECT_NEAR(*height, 1.65, 1e-9);
  EXPECT_FALSE(EstimateCameraHeight(views, [](std::size_t) { return LaserScan{}; }));
}

TEST(FreeSpaceRays, OptionsAreChecked) {
  FreeSpaceOptions options;
  EXPECT_EQ(options.Check(), "");
  options.band_edges_m = {0.0, 10.0, 5.0};
  EXPECT_FALSE(options.Check().empty());
  options = FreeSpaceOptions{};
  options.ray_stride = 0;
  EXPECT_FALSE(options.Check().empty());
  options = FreeSpaceOptions{};
  options.tau_m = -1.0;
  EXPECT_FALSE(options.Check().empty());
}

}  // namespace
}  // namespace edgecarve::eval
