#include <gtest/gtest.h>

#include <cmath>

#include "core/common/camera.h"
#include "core/common/pose.h"
#include "core/frontend/epipolar.h"

namespace edgecarve {
namespace {

PinholeIntrinsics SmallCamera() {
  PinholeIntrinsics k;
  k.fx = 100.0;
  k.fy = 100.0;
  k.cx = 50.0;
  k.cy = 40.0;
  k.width = 100;
  k.height = 80;
  return k;
}

Rigid3d Translation(double x, double y, double z) {
  Rigid3d t = Rigid3d::Identity();
  t.translation() = Eigen::Vector3d(x, y, z);
  return t;
}

// Camera b one metre to the right of camera a, same orientation:
// b_from_a has t = (-1, 0, 0), E = [t]x = [[0,0,0],[0,0,1],[0,-1,0]], and by
// hand F = K^-T E K^-1 = [[0,0,0],[0,0,0.01],[0,-0.01,0]]: epipolar lines are
// the image rows.
TEST(EpipolarTest, LateralTranslationMatchesHandComputedF) {
  const Eigen::Matrix3d f =
      FundamentalFromPoses(SmallCamera(), Rigid3d::Identity(), Translation(1.0, 0.0, 0.0));
  Eigen::Matrix3d expected;
  expected << 0.0, 0.0, 0.0, 0.0, 0.0, 0.01, 0.0, -0.01, 0.0;
  EXPECT_LT((f - expected).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_NEAR(EpipolarDistance(f, {10.0, 20.0}, {70.0, 20.0}), 0.0, 1e-12);
  EXPECT_NEAR(EpipolarDistance(f, {10.0, 20.0}, {70.0, 45.0}), 25.0, 1e-12);
  EXPECT_NEAR(EpipolarDistance(f, {10.0, 20.0}, {3.0, 8.5}), 11.5, 1e-12);
}

// Forward motion: b_from_a has t = (0, 0, -1), E = [[0,1,0],[-1,0,0],[0,0,0]],
// F = K^-T E K^-1 = 1e-4 * [[0,1,-40],[-1,0,50],[40,-50,0]]: lines through
// the principal point (the epipole).
TEST(EpipolarTest, ForwardTranslationMatchesHandComputedF) {
  const Eigen::Matrix3d f =
      FundamentalFromPoses(SmallCamera(), Rigid3d::Identity(), Translation(0.0, 0.0, 1.0));
  Eigen::Matrix3d expected;
  expected << 0.0, 1.0, -40.0, -1.0, 0.0, 50.0, 40.0, -50.0, 0.0;
  expected *= 1e-4;
  EXPECT_LT((f - expected).cwiseAbs().maxCoeff(), 1e-15);
  // The pixel (80, 40) lies on the horizontal line through the epipole.
  EXPECT_NEAR(EpipolarDistance(f, {80.0, 40.0}, {95.0, 40.0}), 0.0, 1e-12);
  EXPECT_NEAR(EpipolarDistance(f, {80.0, 40.0}, {95.0, 47.0}), 7.0, 1e-12);
}

TEST(EpipolarTest, ProjectionsOfScenePointsSatisfyTheConstraint) {
  const PinholeIntrinsics k = SmallCamera();
  Rigid3d world_from_a = Translation(0.3, -0.2, 0.1);
  world_from_a.linear() = RotationFromRollPitchYaw(0.05, -0.1, 0.2);
  Rigid3d world_from_b = Translation(1.1, 0.4, 0.9);
  world_from_b.linear() = RotationFromRollPitchYaw(-0.02, 0.15, 0.1);
  const Eigen::Matrix3d f = FundamentalFromPoses(k, world_from_a, world_from_b);
  for (const Eigen::Vector3d& point :
       {Eigen::Vector3d(0.5, 0.2, 8.0), Eigen::Vector3d(-2.0, 1.0, 15.0),
        Eigen::Vector3d(1.0, -0.5, 4.0)}) {
    const auto pa = k.Project(world_from_a.inverse() * point);
    const auto pb = k.Project(world_from_b.inverse() * point);
    ASSERT_TRUE(pa && pb);
    EXPECT_LT(EpipolarDistance(f, *pa, *pb), 1e-9);
    EXPECT_GT(EpipolarDistance(f, *pa, *pb + Eigen::Vector2d(0.0, 3.0)), 0.5);
  }
}

TEST(EpipolarTest, NoBaselineGivesUndefinedLine) {
  const Eigen::Matrix3d f =
      FundamentalFromPoses(SmallCamera(), Rigid3d::Identity(), Rigid3d::Identity());
  EXPECT_EQ(f.norm(), 0.0);
  EXPECT_TRUE(std::isinf(EpipolarDistance(f, {10.0, 10.0}, {10.0, 10.0})));
}

}  // namespace
}  // namespace edgecarve
