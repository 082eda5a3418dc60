// The front-end on the 51 frames of the real KITTI sample (drive 0009).
#include <gtest/gtest.h>

#include <vector>

#include "core/frontend/edge_point_frontend.h"
#include "drivers/replay/kitti_raw.h"
#include "tests/common/test_support.h"

namespace edgecarve {
namespace {

struct KittiRun {
  std::size_t points = 0;
  double mean_reprojection_px = 0.0;
  double max_range_m = 0.0;
  int keyframes = 0;
  FrontendStats totals;
};

struct LoadedDrive {
  PinholeIntrinsics intrinsics;
  std::vector<Frame> frames;
  std::vector<Rigid3d> poses;
};

const LoadedDrive& Load(const std::filesystem::path& drive_dir) {
  static const LoadedDrive loaded = [&] {
    const KittiRawDrive drive = KittiRawDrive::Open(drive_dir);
    LoadedDrive out;
    out.intrinsics = drive.Intrinsics();
    for (std::size_t i = 0; i < drive.NumFrames(); ++i) {
      Frame frame;
      frame.sequence = drive.FileIndex(i);
      frame.time_ns = drive.FrameTime(i);
      frame.image = drive.LoadImage(i);
      out.frames.push_back(std::move(frame));
      out.poses.push_back(drive.WorldFromCamera(i));
    }
    return out;
  }();
  return loaded;
}

KittiRun RunOn(const LoadedDrive& drive, const FrontendOptions& options) {
  EdgePointFrontend frontend(options, drive.intrinsics);
  KittiRun run;
  double sum = 0.0;
  auto take = [&](const MapUpdate& update) {
    for (const MapPoint& p : update.points) {
      sum += p.mean_reprojection_error_px;
      ++run.points;
    }
  };
  for (std::size_t i = 0; i < drive.frames.size(); ++i) {
    const FrontendResult r = frontend.ProcessFrame(drive.frames[i], drive.poses[i]);
    if (r.update) take(*r.update);
  }
  take(frontend.Finish());
  run.totals = frontend.Totals();
  run.keyframes = run.totals.keyframes;
  run.mean_reprojection_px = run.points > 0 ? sum / static_cast<double>(run.points) : 0.0;
  return run;
}

TEST(FrontendKittiTest, EdgePointsAtStep10And40) {
  EDGECARVE_REQUIRE_KITTI_SAMPLE(drive_dir);
  const LoadedDrive& drive = Load(drive_dir);
  ASSERT_EQ(drive.frames.size(), 51U);
  FrontendOptions options;
  const KittiRun dense = RunOn(drive, options);
  ASSERT_EQ(dense.keyframes, 11);
  const double per_keyframe = static_cast<double>(dense.points) / dense.keyframes;
  RecordProperty("points_per_keyframe_step10", std::to_string(per_keyframe));
  EXPECT_GE(per_keyframe, 1000.0);
  EXPECT_LE(dense.mean_reprojection_px, 1.0);
  EXPECT_EQ(dense.totals.accepted, static_cast<int>(dense.points));

  options.edge_points.chain_step_px = 40;
  const KittiRun sparse = RunOn(drive, options);
  const double sparse_per_keyframe = static_cast<double>(sparse.points) / sparse.keyframes;
  RecordProperty("points_per_keyframe_step40", std::to_string(sparse_per_keyframe));
  EXPECT_LE(sparse.mean_reprojection_px, 1.0);
  // Fewer candidates (not a quarter: a chain shorter than 40 px still gives
  // one point) and as many points per candidate: proportionally fewer points.
  const double ratio = per_keyframe / sparse_per_keyframe;
  const double candidate_ratio =
      static_cast<double>(dense.totals.extracted) / sparse.totals.extracted;
  RecordProperty("ratio_points", std::to_string(ratio));
  RecordProperty("ratio_candidates", std::to_string(candidate_ratio));
  EXPECT_GT(ratio, 2.0);
  EXPECT_LT(ratio, 6.0);
  EXPECT_NEAR(ratio / candidate_ratio, 1.0, 0.3);
}

TEST(FrontendKittiTest, HarrisAndFastRunOnTheSameFrames) {
  EDGECARVE_REQUIRE_KITTI_SAMPLE(drive_dir);
  const LoadedDrive& drive = Load(drive_dir);
  for (DetectorKind kind : {DetectorKind::kHarris, DetectorKind::kFast}) {
    FrontendOptions options;
    options.detector = kind;
    const KittiRun run = RunOn(drive, options);
    EXPECT_GT(run.points, 100U * static_cast<std::size_t>(run.keyframes)) << ToString(kind);
    EXPECT_LE(run.mean_reprojection_px, 1.0) << ToString(kind);
    EXPECT_GT(run.totals.extracted, 0) << ToString(kind);
  }
}

}  // namespace
}  // namespace edgecarve
