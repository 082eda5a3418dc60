#include "tools/eval/ground_truth.h"

#include <gtest/gtest.h>

#include <random>

#include "tests/tools/eval/synthetic_scene.h"
#include "tests/tools/eval/test_meshes.h"
#include "tools/eval/render.h"
#include "tools/eval/sampling.h"

namespace edgecarve::eval {
namespace {

TEST(GroundTruth, ParseFrameRange) {
  auto r = ParseFrameRange("3:10");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->first, 3U);
  EXPECT_EQ(r->last, 10U);
  r = ParseFrameRange("5:");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->first, 5U);
  EXPECT_FALSE(r->last);
  r = ParseFrameRange(":4");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->first, 0U);
  EXPECT_EQ(r->last, 4U);
  r = ParseFrameRange("7");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->last, 8U);
  EXPECT_FALSE(ParseFrameRange("a:b"));
  EXPECT_FALSE(ParseFrameRange("-1:3"));
  EXPECT_FALSE(ParseFrameRange("1:2:3"));
}

TEST(GroundTruth, VoxelDownsampleKeepsOneRealPointPerVoxel) {
  std::vector<Eigen::Vector3d> points = {
      {0.01, 0.01, 0.01}, {0.05, 0.05, 0.05}, {0.09, 0.09, 0.09},  // one voxel, middle wins
      {1.05, 0.0, 0.0},                                            // alone
      {-0.05, 0.0, 0.0},                                           // negative side: own voxel
  };
  const auto out = VoxelDownsample(points, 0.1);
  ASSERT_EQ(out.size(), 3U);
  EXPECT_EQ(out[0], points[1]);
  EXPECT_EQ(out[1], points[3]);
  EXPECT_EQ(out[2], points[4]);
  EXPECT_EQ(VoxelDownsample(points, 0.0).size(), points.size());

  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 2.0);
  std::vector<Eigen::Vector3d> cloud;
  for (int i = 0; i < 20000; ++i) cloud.emplace_back(u(rng), u(rng), u(rng));
  const auto thinned = VoxelDownsample(cloud, 0.5);
  EXPECT_EQ(thinned.size(), 64U);  // 4 x 4 x 4 voxels, all occupied
}

TEST(GroundTruth, SurfaceSamplesAreOnTheSurfaceAndEvenlySpread) {
  const TriangleMesh mesh = testing::Square(0, 10, 0, 10, 2.0, 5);
  const SurfaceSamples samples = SampleSurface(mesh, 50.0, 1'000'000, 1);
  EXPECT_NEAR(samples.area_m2, 100.0, 1e-9);
  EXPECT_NEAR(static_cast<double>(samples.points.size()), 5000.0, 1.0);
  int left_half = 0;
  for (std::size_t k = 0; k < samples.points.size(); ++k) {
    const Eigen::Vector3d& p = samples.points[k];
    EXPECT_DOUBLE_EQ(p.z(), 2.0);
    EXPECT_GE(p.x(), 0.0);
    EXPECT_LE(p.x(), 10.0);
    left_half += p.x() < 5.0 ? 1 : 0;
    ASSERT_LT(samples.triangles[k], mesh.triangles.size());
  }
  // Stratified sampling: each half of the area holds its half of the samples.
  EXPECT_NEAR(left_half, 2500, 60);
  EXPECT_EQ(SampleSurface(mesh, 50.0, 100, 1).points.size(), 100U);  // the cap
  EXPECT_TRUE(SampleSurface(TriangleMesh{}, 50.0, 100, 1).points.empty());
}

TEST(GroundTruth, RenderDepthOfAPlane) {
  const TriangleMesh ground = testing::Square(-20, 20, -20, 20, 0.0, 4);
  const CameraView camera = testing::DownCamera(0, 0, 10);
  const PinholeIntrinsics k = testing::DownCameraIntrinsics();
  const DepthImage depth = RenderDepth(ground, k, camera.camera_from_world);
  for (int v = 0; v < k.height; v += 9) {
    for (int u = 0; u < k.width; u += 9) {
      EXPECT_NEAR(depth.DepthAt(u, v), 10.0, 1e-4);
      EXPECT_GE(depth.TriangleAt(u, v), 0);
    }
  }
  // A plane through the camera gets clipped at the near plane, not dropped.
  TriangleMesh wall = testing::Square(-20, 20, -20, 20, 0.0, 1);
  for (auto& v : wall.vertices) v = Eigen::Vector3d(v.x(), 5.0 + 0.5 * v.y(), v.y() + 10.0);
  const DepthImage clipped = RenderDepth(wall, k, camera.camera_from_world);
  int covered = 0;
  for (const float d : clipped.depth) covered += std::isfinite(d) ? 1 : 0;
  EXPECT_GT(covered, 0);
}

TEST(GroundTruth, ExactSurfaceKeepsOnlyWhatTheCamerasSee) {
  // A roof square above a ground square: the camera above sees the roof and
  // the ground around it, never the ground under the roof.
  TriangleMesh scene = testing::Square(-8, 8, -8, 8, 0.0, 8);
  const TriangleMesh roof = testing::Square(-2, 2, -2, 2, 3.0, 2);
  const auto base = static_cast<std::uint32_t>(scene.vertices.size());
  scene.vertices.insert(scene.vertices.end(), roof.vertices.begin(), roof.vertices.end());
  for (auto t : roof.triangles) scene.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});

  GroundTruthOptions options;
  options.voxel_m = 0.0;
  const GroundTruth gt =
      MeshGroundTruth({testing::DownCamera(0, 0, 10)}, testing::DownCameraIntrinsics(), GeoOrigin{},
                      scene, options);
  EXPECT_EQ(gt.source, "gt_mesh");
  ASSERT_GT(gt.points.size(), 1000U);
  int roof_points = 0;
  for (const Eigen::Vector3d& p : gt.points) {
    const bool under_roof = std::abs(p.x()) < 1.9 && std::abs(p.y()) < 1.9 && p.z() < 1.0;
    EXPECT_FALSE(under_roof) << p.transpose();
    roof_points += p.z() > 2.0 ? 1 : 0;
  }
  EXPECT_GT(roof_points, 1000);
  // Range limit: nothing beyond max_range_m of the camera.
  options.max_range_m = 10.5;
  const GroundTruth near =
      MeshGroundTruth({testing::DownCamera(0, 0, 10)}, testing::DownCameraIntrinsics(), GeoOrigin{},
                      scene, options);
  for (const Eigen::Vector3d& p : near.points) {
    EXPECT_LE((p - Eigen::Vector3d(0, 0, 10)).norm(), 10.5 + 1e-9);
  }
}

}  // namespace
}  // namespace edgecarve::eval
