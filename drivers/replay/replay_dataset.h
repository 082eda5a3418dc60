// A recorded drive behind one interface, whatever its layout, and the
// CameraSource/PoseSource that replay it through the same queues as live
// sources.
//
// Layouts (detected by OpenReplayDataset):
//  - KITTI raw drive (image_0X/, oxts/, calib files here or in the parent);
//    a drive written by edgecarve-sim has this layout plus gt_mesh.ply;
//    a folder holding exactly one *_drive_*_sync drive (e.g. the dataset
//    root) is accepted too;
//  - KITTI odometry sequence (image_0/, times.txt, calib.txt, poses);
//  - a recording made by edgecarved --record (recording.txt, frames.txt,
//    images/; drivers/replay/recording.h).
#pragma once

#include <atomic>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "core/common/camera.h"
#include "core/common/geo.h"
#include "core/common/image.h"
#include "drivers/interface/camera_source.h"
#include "drivers/interface/pose_source.h"

namespace edgecarve {

enum class ReplayLayout { kKittiRaw, kGeneratedDrive, kKittiOdometry, kRecording };
const char* ToString(ReplayLayout layout);

class ReplayDataset {
 public:
  virtual ~ReplayDataset() = default;

  virtual ReplayLayout Layout() const = 0;
  virtual std::filesystem::path Path() const = 0;
  virtual std::size_t NumFrames() const = 0;
  virtual TimestampNs FrameTime(std::size_t i) const = 0;
  // Source frame number (the file index), used as Frame::sequence.
  virtual std::uint64_t FrameSequence(std::size_t i) const = 0;
  virtual GrayImage LoadImage(std::size_t i) const = 0;  // throws InputError
  virtual const PinholeIntrinsics& Intrinsics() const = 0;
  // Vehicle poses in time order (KITTI raw: the IMU at each OXTS record;
  // odometry: camera 0 at each frame).
  virtual const std::vector<PoseSample>& VehiclePoses() const = 0;
  virtual Rigid3d VehicleFromCamera() const = 0;
  // Invalid (valid == false) for layouts without a geodetic frame.
  virtual GeoOrigin Origin() const = 0;
  // "enu" (local ENU at Origin()) or "kitti_odometry" (first camera frame).
  virtual std::string FrameConvention() const = 0;
};

// Detects the layout and opens it; throws InputError saying what was
// expected when the folder matches no known layout.
std::unique_ptr<ReplayDataset> OpenReplayDataset(const std::filesystem::path& path);

enum class ReplayRate {
  kMax,       // as fast as the consumer takes data
  kRealtime,  // paced by the recorded timestamps
};

// Maps recorded time to wall time for every source of one replay, anchored
// at the earliest recorded time so sources stay in step. Thread-safe.
class ReplayClock {
 public:
  // `time_scale`: recorded seconds per wall second (kRealtime only).
  // `anchor_realtime_ns` > 0: the CLOCK_REALTIME instant at which
  // `first_recorded_time` is due, so that several processes (a daemon and
  // its restarts) share one timeline; records already late by more than
  // Late() are then skipped by the sources, as a live sensor would not have
  // delivered them. 0: the first call anchors the timeline at "now".
  ReplayClock(ReplayRate rate, TimestampNs first_recorded_time, double time_scale = 1.0,
              TimestampNs anchor_realtime_ns = 0)
      : rate_(rate),
        first_recorded_time_(first_recorded_time),
        time_scale_(time_scale > 0.0 ? time_scale : 1.0),
        anchor_realtime_ns_(anchor_realtime_ns) {}

  ReplayRate Rate() const { return rate_; }
  // Wall time left until `recorded_time` is due (<= 0: due now); always 0
  // in kMax. The first call anchors the mapping.
  DurationNs TimeUntilDue(TimestampNs recorded_time);
  // Sleeps until `recorded_time` is due, `timeout_ns` passed or `stop` turns
  // true (checked every 10 ms). True when due.
  bool WaitUntilDue(TimestampNs recorded_time, DurationNs timeout_ns,
                    const std::atomic<bool>& stop);
  // With a fixed anchor: true when the record was due more than `late_ns`
  // of wall time ago (the sources skip it).
  bool Missed(TimestampNs recorded_time, DurationNs late_ns);

 private:
  const ReplayRate rate_;
  const TimestampNs first_recorded_time_;
  const double time_scale_;
  const TimestampNs anchor_realtime_ns_;
  std::once_flag anchor_once_;
  TimestampNs wall_anchor_ = 0;  // monotonic ns of first_recorded_time_
};

// Replays the images. Unreadable frames are logged, counted in
// Counters().bad_input and skipped.
class ReplayCameraSource final : public CameraSource {
 public:
  ReplayCameraSource(std::shared_ptr<const ReplayDataset> dataset,
                     std::shared_ptr<ReplayClock> clock);

  std::string Name() const override;
  std::string Open() override;
  std::string Configure() override;
  std::string Start() override;
  void Stop() override;
  ReadStatus Read(Frame* frame, DurationNs timeout_ns) override;
  std::optional<PinholeIntrinsics> Intrinsics() const override { return dataset_->Intrinsics(); }

 private:
  enum class State { kClosed, kOpen, kConfigured, kStreaming };
  std::shared_ptr<const ReplayDataset> dataset_;
  std::shared_ptr<ReplayClock> clock_;
  State state_ = State::kClosed;
  std::size_t next_ = 0;
  std::atomic<bool> stop_{false};
};

// Replays the vehicle poses.
class ReplayPoseSource final : public PoseSource {
 public:
  ReplayPoseSource(std::shared_ptr<const ReplayDataset> dataset,
                   std::shared_ptr<ReplayClock> clock);

  std::string Name() const override;
  std::string Start() override;
  void Stop() override;
  ReadStatus Read(PoseSample* sample, DurationNs timeout_ns) override;
  std::optional<GeoOrigin> Origin() const override;

 private:
  std::shared_ptr<const ReplayDataset> dataset_;
  std::shared_ptr<ReplayClock> clock_;
  bool started_ = false;
  std::size_t next_ = 0;
  std::atomic<bool> stop_{false};
};

}  // namespace edgecarve
