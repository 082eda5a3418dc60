#include "core/common/camera.h"

#include <gtest/gtest.h>

#include "core/common/options.h"

namespace edgecarve {
namespace {

PinholeIntrinsics KittiLike() { return {721.5377, 721.5377, 609.5593, 172.854, 1242, 375}; }

TEST(PinholeIntrinsics, ProjectUnprojectRoundTrip) {
  const auto k = KittiLike();
  ASSERT_TRUE(CheckMessage(k).empty());
  const Eigen::Vector3d p(1.5, -0.7, 12.0);
  const auto pixel = k.Project(p);
  ASSERT_TRUE(pixel.has_value());
  EXPECT_NEAR((k.Unproject(*pixel) * p.z() - p).norm(), 0.0, 1e-9);
  EXPECT_TRUE(k.Contains(*pixel));
}

TEST(PinholeIntrinsics, BehindCameraHasNoProjection) {
  EXPECT_FALSE(KittiLike().Project(Eigen::Vector3d(0, 0, -1)).has_value());
  EXPECT_FALSE(KittiLike().Project(Eigen::Vector3d(0, 0, 0)).has_value());
}

TEST(PinholeIntrinsics, CheckRejectsBadValues) {
  auto k = KittiLike();
  k.fx = 0;
  EXPECT_FALSE(CheckMessage(k).empty());
  k = KittiLike();
  k.width = 0;
  EXPECT_FALSE(CheckMessage(k).empty());
}

}  // namespace
}  // namespace edgecarve
