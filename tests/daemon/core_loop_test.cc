#include "daemon/core_loop.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

namespace edgecarve {
namespace {

constexpr DurationNs kMs = kNanosPerMilli;
constexpr TimestampNs kT0 = 1'600'000'000'000'000'000;

// Records what the core hands it; optionally slow.
class RecordingBuilder : public MapBuilder {
 public:
  struct Call {
    std::uint64_t sequence;
    Rigid3d world_from_camera;
    DurationNs budget_ns;
    int level;
  };
  FrameWork ProcessFrame(const Frame& frame, const Rigid3d& world_from_camera, DurationNs budget_ns,
                         int degrade_level) override {
    if (work_ms.load() > 0) std::this_thread::sleep_for(std::chrono::milliseconds(work_ms.load()));
    calls.push_back({frame.sequence, world_from_camera, budget_ns, degrade_level});
    FrameWork work;
    work.keyframe = frame.sequence % 5 == 0;
    return work;
  }
  void Finish() override { ++finished; }
  std::shared_ptr<const TriangleMesh> LiveMesh() override {
    auto mesh = std::make_shared<TriangleMesh>();
    mesh->vertices = {Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY()};
    mesh->triangles = {{0, 1, 2}};
    return mesh;
  }
  MapCounts Counts() const override {
    MapCounts counts;
    counts.points_total = calls.size();
    return counts;
  }

  std::atomic<int> work_ms{0};  // changed by the test while the core runs
  int finished = 0;
  std::vector<Call> calls;
};

PoseSample VehicleAt(TimestampNs t) {
  // 10 m/s east with a slow yaw, so interpolation of both parts is visible.
  const double s = NanosToSeconds(t - kT0);
  PoseSample sample;
  sample.time_ns = t;
  sample.world_from_vehicle = Rigid3d::Identity();
  sample.world_from_vehicle.linear() = RotationFromRollPitchYaw(0, 0, 0.1 * s);
  sample.world_from_vehicle.translation() = Eigen::Vector3d(10.0 * s, 0, 0);
  return sample;
}

Rigid3d Extrinsic() {
  Rigid3d t = Rigid3d::Identity();
  t.linear() = RotationFromRollPitchYaw(-M_PI / 2, 0, -M_PI / 2);
  t.translation() = Eigen::Vector3d(1.5, 0.2, 1.6);
  return t;
}

struct Rig {
  explicit Rig(bool lossless, DaemonOptions o = {})
      : options(std::move(o)), frames(4, 2, lossless), poses(4096, lossless) {
    options.snapshots.view_period_s = 0.05;
    inputs.frames = &frames;
    inputs.poses = {&poses};
    inputs.vehicle_from_camera = Extrinsic();
    inputs.lossless = lossless;
  }
  void PushFrame(std::uint64_t sequence, TimestampNs t) {
    Frame* frame = frames.Acquire(kNanosPerSecond);
    ASSERT_NE(frame, nullptr);
    frame->sequence = sequence;
    frame->time_ns = t;
    while (!frames.Publish(kNanosPerSecond)) {
    }
  }
  DaemonOptions options;
  FrameQueue frames;
  PoseQueue poses;
  CoreInputs inputs;
};

TEST(CoreLoopTest, InterpolatesPosesAndAppliesTheExtrinsic) {
  Rig rig(/*lossless=*/true);
  RecordingBuilder builder;
  CoreLoop core(rig.options, rig.inputs, &builder, nullptr);
  core.Start();
  std::thread poses([&] {
    for (int i = 0; i <= 200; ++i) rig.poses.Push(VehicleAt(kT0 + i * 10 * kMs), kNanosPerSecond);
    rig.poses.CloseProducer();
  });
  for (std::uint64_t k = 0; k < 19; ++k) rig.PushFrame(k, kT0 + 3 * kMs + k * 100 * kMs);
  rig.frames.CloseProducer();
  poses.join();
  core.Join();
  ASSERT_EQ(builder.calls.size(), 19U);
  EXPECT_EQ(builder.finished, 1);
  for (const auto& call : builder.calls) {
    const TimestampNs t = kT0 + 3 * kMs + static_cast<TimestampNs>(call.sequence) * 100 * kMs;
    const Rigid3d expected = VehicleAt(t).world_from_vehicle * Extrinsic();
    EXPECT_NEAR((call.world_from_camera.translation() - expected.translation()).norm(), 0.0, 1e-9);
    EXPECT_NEAR(RotationAngleBetween(call.world_from_camera, expected), 0.0, 1e-6);
    EXPECT_EQ(call.budget_ns, 0);  // lossless: no budget
  }
  const auto& c = core.Counters();
  EXPECT_EQ(c.frames_processed.load(), 19U);
  EXPECT_EQ(c.frames_no_pose.load(), 0U);
  EXPECT_EQ(c.keyframes.load(), 4U);
  EXPECT_TRUE(c.finished.load());
  EXPECT_EQ(core.View()->live->triangles.size(), 1U);
  EXPECT_EQ(core.View()->frames, 19U);
}

TEST(CoreLoopTest, FramesWithoutAPoseAreDroppedAndCounted) {
  DaemonOptions options;
  options.sources.pose_wait_ms = 20;
  Rig rig(/*lossless=*/false, options);
  RecordingBuilder builder;
  // Poses cover [100 ms, 500 ms] only, with a 300 ms hole in the middle.
  for (int ms : {100, 150, 200, 500}) rig.poses.Push(VehicleAt(kT0 + ms * kMs), 0);
  CoreLoop core(rig.options, rig.inputs, &builder, nullptr);
  core.Start();
  const std::vector<int> frame_ms = {50, 120, 180, 350, 480, 700};
  for (std::size_t k = 0; k < frame_ms.size(); ++k) {
    rig.PushFrame(k, kT0 + frame_ms[k] * kMs);
    std::this_thread::sleep_for(std::chrono::milliseconds(60));  // the core keeps up
  }
  rig.frames.CloseProducer();
  core.Join();
  const auto& c = core.Counters();
  // 50: before every pose; 350: gap of 300 ms > max_pose_gap 500? no: gap ok; 700: no later pose.
  std::vector<std::uint64_t> processed;
  for (const auto& call : builder.calls) processed.push_back(call.sequence);
  EXPECT_EQ(processed, (std::vector<std::uint64_t>{1, 2, 3, 4}));
  EXPECT_EQ(c.frames_no_pose.load(), 2U);
  EXPECT_GE(c.pose_wait.max_ns.load(), 15 * kMs);  // frame 700 waited for a later pose
}

TEST(CoreLoopTest, PoseGapLargerThanTheMaximumDropsTheFrame) {
  DaemonOptions options;
  options.sources.max_pose_gap_ms = 100;
  Rig rig(/*lossless=*/true, options);
  RecordingBuilder builder;
  for (int ms : {0, 50, 400, 450}) rig.poses.Push(VehicleAt(kT0 + ms * kMs), 0);
  rig.poses.CloseProducer();
  CoreLoop core(rig.options, rig.inputs, &builder, nullptr);
  rig.PushFrame(0, kT0 + 25 * kMs);
  rig.PushFrame(1, kT0 + 200 * kMs);
  rig.PushFrame(2, kT0 + 425 * kMs);
  rig.frames.CloseProducer();
  core.Run();
  ASSERT_EQ(builder.calls.size(), 2U);
  EXPECT_EQ(builder.calls[1].sequence, 2U);
  EXPECT_EQ(core.Counters().frames_no_pose.load(), 1U);
}

TEST(CoreLoopTest, OverBudgetFramesDegradeAndRecover) {
  DaemonOptions options;
  options.budget.frame_budget_ms = 5;
  options.budget.degrade_after = 2;
  options.budget.recover_after = 3;
  options.budget.max_level = 2;
  Rig rig(/*lossless=*/false, options);
  RecordingBuilder builder;
  builder.work_ms = 20;
  for (int i = 0; i <= 400; ++i) rig.poses.Push(VehicleAt(kT0 + i * 10 * kMs), 0);
  rig.poses.CloseProducer();
  CoreLoop core(rig.options, rig.inputs, &builder, nullptr);
  core.Start();
  for (std::uint64_t k = 0; k < 8; ++k) {
    rig.PushFrame(k, kT0 + k * 100 * kMs);
    std::this_thread::sleep_for(std::chrono::milliseconds(40));
  }
  for (int i = 0; i < 50 && core.Counters().frames_processed.load() < 8; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(core.Counters().degrade_level.load(), 2);  // capped at max_level
  EXPECT_GE(core.Counters().budget_overruns.load(), 8U);
  builder.work_ms = 0;  // now cheap: the level comes back down
  for (std::uint64_t k = 8; k < 16; ++k) {
    rig.PushFrame(k, kT0 + k * 100 * kMs);
    std::this_thread::sleep_for(std::chrono::milliseconds(40));
  }
  rig.frames.CloseProducer();
  core.Join();
  EXPECT_EQ(core.Counters().degrade_level.load(), 0);
  EXPECT_EQ(builder.calls.back().budget_ns, 5 * kMs);
  int max_level = 0;
  for (const auto& call : builder.calls) max_level = std::max(max_level, call.level);
  EXPECT_EQ(max_level, 2);
}

TEST(CoreLoopTest, StallHookStopsTheHeartbeat) {
  DaemonOptions options;
  options.debug.stall_core_after_frames = 2;
  Rig rig(/*lossless=*/true, options);
  RecordingBuilder builder;
  for (int i = 0; i <= 100; ++i) rig.poses.Push(VehicleAt(kT0 + i * 10 * kMs), 0);
  CoreLoop core(rig.options, rig.inputs, &builder, nullptr);
  core.Start();
  for (std::uint64_t k = 0; k < 3; ++k) rig.PushFrame(k, kT0 + k * 100 * kMs);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const std::uint64_t beat = core.Counters().heartbeat.load();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ(core.Counters().heartbeat.load(), beat);
  EXPECT_EQ(core.Counters().frames_processed.load(), 2U);
  core.RequestStop();  // a stalled core still stops
  core.Join();
  EXPECT_EQ(builder.calls.size(), 2U);
}

}  // namespace
}  // namespace edgecarve
