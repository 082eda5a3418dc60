#include "daemon/pose_track.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace edgecarve {
namespace {

PoseSample At(TimestampNs t, double x, double yaw = 0.0) {
  PoseSample s;
  s.time_ns = t;
  s.world_from_vehicle = Rigid3d::Identity();
  s.world_from_vehicle.linear() = RotationFromRollPitchYaw(0, 0, yaw);
  s.world_from_vehicle.translation() = Eigen::Vector3d(x, 0, 0);
  return s;
}

constexpr DurationNs kMs = kNanosPerMilli;

TEST(PoseTrackTest, InterpolatesBetweenBracketingSamples) {
  PoseTrack track(500 * kMs);
  ASSERT_TRUE(track.Add(At(0, 0.0, 0.0)));
  ASSERT_TRUE(track.Add(At(100 * kMs, 1.0, 0.2)));
  Rigid3d pose;
  ASSERT_EQ(track.Lookup(25 * kMs, &pose), PoseLookup::kOk);
  EXPECT_NEAR(pose.translation().x(), 0.25, 1e-12);
  EXPECT_NEAR(RotationAngleBetween(pose, At(0, 0, 0.05).world_from_vehicle), 0.0, 1e-9);
  ASSERT_EQ(track.Lookup(100 * kMs, &pose), PoseLookup::kOk);
  EXPECT_NEAR(pose.translation().x(), 1.0, 1e-12);
}

TEST(PoseTrackTest, ReportsWhyALookupFails) {
  PoseTrack track(150 * kMs);
  Rigid3d pose;
  EXPECT_EQ(track.Lookup(0, &pose), PoseLookup::kNeedLater);
  track.Add(At(100 * kMs, 0));
  track.Add(At(400 * kMs, 3));
  EXPECT_EQ(track.Lookup(50 * kMs, &pose), PoseLookup::kBefore);
  EXPECT_EQ(track.Lookup(200 * kMs, &pose), PoseLookup::kGap);
  EXPECT_EQ(track.Lookup(401 * kMs, &pose), PoseLookup::kNeedLater);
}

TEST(PoseTrackTest, RejectsBackwardsAndInvalidSamples) {
  PoseTrack track(kNanosPerSecond);
  EXPECT_TRUE(track.Add(At(100, 0)));
  EXPECT_FALSE(track.Add(At(50, 0)));
  PoseSample bad = At(200, std::numeric_limits<double>::quiet_NaN());
  EXPECT_FALSE(track.Add(bad));
  EXPECT_TRUE(track.Add(At(100, 1)));  // equal times are allowed
  EXPECT_EQ(track.Rejected(), 2U);
  EXPECT_EQ(track.Size(), 2U);
}

TEST(PoseTrackTest, FeedsOnlyAsFarAsNeededAndTrims) {
  PoseQueue queue(16, false);
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(queue.Push(At(i * 10 * kMs, i), 0));
  PoseTrack track(kNanosPerSecond);
  track.FeedUntil(queue, 35 * kMs);
  EXPECT_EQ(track.Size(), 5U);  // 0..40 ms: the first at or after 35 ms stops the feed
  EXPECT_EQ(queue.Depth(), 5U);
  Rigid3d pose;
  ASSERT_EQ(track.Lookup(35 * kMs, &pose), PoseLookup::kOk);
  EXPECT_NEAR(pose.translation().x(), 3.5, 1e-12);
  track.TrimBefore(35 * kMs);
  EXPECT_EQ(track.Size(), 2U);  // 30 and 40 ms remain
  ASSERT_EQ(track.Lookup(35 * kMs, &pose), PoseLookup::kOk);
}

TEST(PoseQueueTest, OverflowIsCountedNotSilent) {
  PoseQueue queue(16, false);
  for (int i = 0; i < 20; ++i) queue.Push(At(i, 0), 0);
  EXPECT_EQ(queue.Pushed(), 16U);
  EXPECT_EQ(queue.Overflows(), 4U);
}

}  // namespace
}  // namespace edgecarve
