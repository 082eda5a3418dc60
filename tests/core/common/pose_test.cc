#include "core/common/pose.h"

#include <gtest/gtest.h>

#include <cmath>

namespace edgecarve {
namespace {

TEST(RollPitchYaw, KittiConventions) {
  // yaw = pi/2 turns the forward axis (x) to north (y).
  const Eigen::Vector3d forward =
      RotationFromRollPitchYaw(0, 0, M_PI / 2) * Eigen::Vector3d::UnitX();
  EXPECT_NEAR((forward - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);
  // Positive pitch = front down.
  const Eigen::Vector3d pitched = RotationFromRollPitchYaw(0, 0.1, 0) * Eigen::Vector3d::UnitX();
  EXPECT_LT(pitched.z(), 0.0);
  // Positive roll = left side up: the left axis (y) gains height.
  const Eigen::Vector3d rolled = RotationFromRollPitchYaw(0.1, 0, 0) * Eigen::Vector3d::UnitY();
  EXPECT_GT(rolled.z(), 0.0);
}

TEST(InterpolatePose, MidpointOfTranslationAndRotation) {
  StampedPose a{0, Rigid3d::Identity()};
  StampedPose b{100, Rigid3d::Identity()};
  b.world_from_camera.translate(Eigen::Vector3d(2, 0, 0));
  b.world_from_camera.rotate(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()));
  const Rigid3d mid = InterpolatePose(a, b, 50);
  EXPECT_NEAR(mid.translation().x(), 1.0, 1e-12);
  EXPECT_NEAR(Eigen::AngleAxisd(mid.linear()).angle(), 0.2, 1e-12);
  EXPECT_TRUE(IsValidRigid(mid));
  // Endpoints are reproduced exactly enough.
  EXPECT_NEAR((InterpolatePose(a, b, 100).matrix() - b.world_from_camera.matrix()).norm(), 0,
              1e-12);
}

TEST(IsValidRigid, RejectsNanAndScale) {
  Rigid3d t = Rigid3d::Identity();
  EXPECT_TRUE(IsValidRigid(t));
  t.translation().x() = std::nan("");
  EXPECT_FALSE(IsValidRigid(t));
  Rigid3d scaled = Rigid3d::Identity();
  scaled.linear() *= 1.01;
  EXPECT_FALSE(IsValidRigid(scaled));
}

TEST(RotationAngleBetween, MatchesConstructedAngle) {
  Rigid3d a = Rigid3d::Identity();
  Rigid3d b = Rigid3d::Identity();
  b.rotate(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 1, 0).normalized()));
  EXPECT_NEAR(RotationAngleBetween(a, b), 0.3, 1e-12);
}

}  // namespace
}  // namespace edgecarve
