// The whole front-end on rendered frames with exact poses and geometry.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <limits>
#include <map>
#include <set>
#include <vector>

#include "core/common/error.h"
#include "core/common/options.h"
#include "core/frontend/edge_point_frontend.h"
#include "tests/support/synthetic_scene.h"

namespace edgecarve {
namespace {

using testing::SyntheticScene;

constexpr int kFrames = 24;

const std::vector<Frame>& RenderedFrames() {
  static const std::vector<Frame> frames = [] {
    std::vector<Frame> out;
    const SyntheticScene scene;
    for (int i = 0; i < kFrames; ++i) out.push_back(scene.Render(i));
    return out;
  }();
  return frames;
}

struct DriveRun {
  std::vector<MapUpdate> updates;
  std::vector<MapPoint> points;
  FrontendStats totals;
  int max_active = 0;
};

// Feeds the rendered frames with poses from pose_of(i); checks the MapUpdate
// contract on the way (cameras sent once, before or with their first point).
DriveRun RunFrontend(const FrontendOptions& options, DurationNs budget_ns = 0,
                     Rigid3d (*pose_of)(int) = nullptr) {
  const SyntheticScene scene;
  EdgePointFrontend frontend(options, scene.Intrinsics());
  DriveRun run;
  std::set<CameraId> sent;
  std::set<PointId> ids;
  auto check = [&](const MapUpdate& update) {
    for (std::size_t i = 0; i < update.cameras.size(); ++i) {
      EXPECT_TRUE(sent.insert(update.cameras[i].id).second) << "camera sent twice";
      if (i > 0) {
        EXPECT_LT(update.cameras[i - 1].id, update.cameras[i].id);
      }
    }
    for (const MapPoint& p : update.points) {
      EXPECT_TRUE(ids.insert(p.id).second) << "point emitted twice";
      EXPECT_TRUE(std::is_sorted(p.seen_by.begin(), p.seen_by.end()));
      EXPECT_GE(p.seen_by.size(), static_cast<std::size_t>(options.filters.min_track_length));
      for (CameraId c : p.seen_by) EXPECT_TRUE(sent.count(c)) << "camera " << c << " not sent";
      run.points.push_back(p);
    }
    run.updates.push_back(update);
  };
  for (int i = 0; i < kFrames; ++i) {
    const Rigid3d pose = pose_of != nullptr ? pose_of(i) : scene.WorldFromCamera(i);
    const FrontendResult result = frontend.ProcessFrame(RenderedFrames()[i], pose, budget_ns);
    EXPECT_EQ(result.update.has_value(), i % options.keyframe_period == 0);
    if (result.update) check(*result.update);
    run.max_active = std::max(run.max_active, result.stats.tracks_out);
  }
  check(frontend.Finish());
  run.totals = frontend.Totals();
  EXPECT_EQ(frontend.ActiveTracks(), 0);
  return run;
}

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

TEST(FrontendSyntheticTest, AcceptedPointsLieOnTheStaticWall) {
  const SyntheticScene scene;
  const DriveRun run = RunFrontend(FrontendOptions());
  ASSERT_GT(run.points.size(), 500U);
  std::vector<double> distances;
  int far = 0;
  double reprojection = 0.0;
  for (const MapPoint& p : run.points) {
    const double d = scene.DistanceToWall(p.point_in_world);
    distances.push_back(d);
    if (d > 0.5) ++far;
    reprojection += p.mean_reprojection_error_px;
  }
  std::printf(
      "synthetic: %zu points, median distance %.4f m, %d farther than 0.5 m, "
      "mean reprojection %.3f px, %d epipolar rejections\n",
      run.points.size(), Median(distances), far,
      reprojection / static_cast<double>(run.points.size()), run.totals.rejected_epipolar);
  EXPECT_LE(Median(distances), 0.05);
  EXPECT_LT(far, static_cast<int>(run.points.size()) / 100 + 1);
  EXPECT_LT(reprojection / static_cast<double>(run.points.size()), 0.5);
  // The moving square's matches break the epipolar constraint.
  EXPECT_GT(run.totals.rejected_epipolar, 50);
  EXPECT_EQ(run.totals.accepted, static_cast<int>(run.points.size()));
  EXPECT_EQ(run.totals.cut_tracks_budget + run.totals.cut_new_points_budget, 0);
}

TEST(FrontendSyntheticTest, ResultsDoNotDependOnTheThreadCount) {
  FrontendOptions one;
  one.num_threads = 1;
  FrontendOptions four;
  four.num_threads = 4;
  const DriveRun a = RunFrontend(one);
  const DriveRun b = RunFrontend(four);
  ASSERT_EQ(a.points.size(), b.points.size());
  for (std::size_t i = 0; i < a.points.size(); ++i) {
    EXPECT_EQ(a.points[i].id, b.points[i].id);
    EXPECT_EQ(a.points[i].point_in_world, b.points[i].point_in_world);
    EXPECT_EQ(a.points[i].seen_by, b.points[i].seen_by);
  }
}

// Poses that claim vertical motion while the image moves sideways: the
// epipolar lines are vertical, the tracks horizontal, so the filter must drop
// nearly every match (and nothing survives as a point).
Rigid3d WrongPose(int frame) {
  Rigid3d pose = Rigid3d::Identity();
  pose.translation() = Eigen::Vector3d(0.0, 0.15 * frame, 0.0);
  return pose;
}

TEST(FrontendSyntheticTest, EpipolarFilterRejectsMotionAgainstThePoses) {
  // The wall moves 6.25 px per frame, so a 3 px bound separates the cases.
  FrontendOptions options;
  options.filters.max_epipolar_distance_px = 3.0;
  const DriveRun wrong = RunFrontend(options, 0, &WrongPose);
  EXPECT_GT(wrong.totals.rejected_epipolar, wrong.totals.tracks_in / 2);
  EXPECT_LT(wrong.totals.accepted, 10);
  const DriveRun right = RunFrontend(options);
  EXPECT_LT(right.totals.rejected_epipolar, right.totals.tracks_in / 10);
  EXPECT_GT(right.totals.accepted, 500);
}

TEST(FrontendSyntheticTest, BudgetCapsTracksAndReportsTheCut) {
  const DriveRun unlimited = RunFrontend(FrontendOptions());
  // A budget far below what tracking needs: the cap must bite.
  const DriveRun limited = RunFrontend(FrontendOptions(), 300 * kNanosPerMicro);
  EXPECT_GT(limited.totals.cut_tracks_budget + limited.totals.cut_new_points_budget +
                limited.totals.extraction_skipped_budget,
            0);
  // Frame 0 has no cost measurement yet; from then on far fewer tracks are run.
  EXPECT_LT(limited.totals.tracks_in, unlimited.totals.tracks_in / 2);
  FrontendOptions capped;
  capped.max_active_tracks = 200;
  const DriveRun hard = RunFrontend(capped);
  EXPECT_LE(hard.max_active, 200);
  EXPECT_GT(hard.totals.cut_new_points_cap, 0);
}

TEST(FrontendSyntheticTest, BadInputIsRejectedWithoutChangingState) {
  const SyntheticScene scene;
  EdgePointFrontend frontend(FrontendOptions(), scene.Intrinsics());
  frontend.ProcessFrame(RenderedFrames()[1], scene.WorldFromCamera(1));
  EXPECT_THROW(frontend.ProcessFrame(RenderedFrames()[0], scene.WorldFromCamera(0)), InputError);
  Frame small;
  small.sequence = 5;
  small.image = GrayImage(10, 10);
  EXPECT_THROW(frontend.ProcessFrame(small, scene.WorldFromCamera(5)), InputError);
  Rigid3d bad = scene.WorldFromCamera(2);
  bad.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(frontend.ProcessFrame(RenderedFrames()[2], bad), InputError);
  EXPECT_NO_THROW(frontend.ProcessFrame(RenderedFrames()[2], scene.WorldFromCamera(2)));
  EXPECT_EQ(frontend.Totals().frames, 2);
  FrontendOptions invalid;
  invalid.keyframe_period = 0;
  EXPECT_THROW(EdgePointFrontend(invalid, scene.Intrinsics()), OptionError);
}

}  // namespace
}  // namespace edgecarve
