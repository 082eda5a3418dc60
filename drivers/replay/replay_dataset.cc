#include "drivers/replay/replay_dataset.h"

#include <algorithm>
#include <thread>

#include "core/common/error.h"
#include "core/common/log.h"
#include "drivers/replay/kitti_odometry.h"
#include "drivers/replay/kitti_raw.h"
#include "drivers/replay/recording.h"

namespace edgecarve {

namespace {
// With a fixed anchor (ReplayClock), records due longer ago than this are
// skipped: a restarted daemon joins the drive where it is now.
constexpr DurationNs kMissedFrameNs = 500 * kNanosPerMilli;
constexpr DurationNs kMissedPoseNs = 1000 * kNanosPerMilli;
}  // namespace

namespace fs = std::filesystem;
namespace {

class KittiRawDataset final : public ReplayDataset {
 public:
  KittiRawDataset(KittiRawDrive drive, ReplayLayout layout)
      : drive_(std::move(drive)), layout_(layout) {
    for (const StampedPose& pose : drive_.ImuPoses()) {
      PoseSample sample;
      sample.time_ns = pose.time_ns;
      sample.world_from_vehicle = pose.world_from_camera;
      poses_.push_back(sample);
    }
    for (std::size_t k = 0; k < poses_.size() && k < drive_.OxtsRecords().size(); ++k) {
      poses_[k].position_sigma_m = drive_.OxtsRecords()[k].pos_accuracy;
    }
  }
  ReplayLayout Layout() const override { return layout_; }
  fs::path Path() const override { return drive_.DriveDir(); }
  std::size_t NumFrames() const override { return drive_.NumFrames(); }
  TimestampNs FrameTime(std::size_t i) const override { return drive_.FrameTime(i); }
  std::uint64_t FrameSequence(std::size_t i) const override { return drive_.FileIndex(i); }
  GrayImage LoadImage(std::size_t i) const override { return drive_.LoadImage(i); }
  const PinholeIntrinsics& Intrinsics() const override { return drive_.Intrinsics(); }
  const std::vector<PoseSample>& VehiclePoses() const override { return poses_; }
  Rigid3d VehicleFromCamera() const override { return drive_.ImuFromCamera(); }
  GeoOrigin Origin() const override { return drive_.Origin(); }
  std::string FrameConvention() const override { return "enu"; }

 private:
  KittiRawDrive drive_;
  ReplayLayout layout_;
  std::vector<PoseSample> poses_;
};

class KittiOdometryDataset final : public ReplayDataset {
 public:
  KittiOdometryDataset(KittiOdometrySequence sequence, fs::path path)
      : sequence_(std::move(sequence)), path_(std::move(path)) {
    for (std::size_t i = 0; i < sequence_.NumFrames(); ++i) {
      PoseSample sample;
      sample.time_ns = sequence_.FrameTime(i);
      sample.world_from_vehicle = sequence_.WorldFromCamera(i);
      poses_.push_back(sample);
    }
  }
  ReplayLayout Layout() const override { return ReplayLayout::kKittiOdometry; }
  fs::path Path() const override { return path_; }
  std::size_t NumFrames() const override { return sequence_.NumFrames(); }
  TimestampNs FrameTime(std::size_t i) const override { return sequence_.FrameTime(i); }
  std::uint64_t FrameSequence(std::size_t i) const override { return i; }
  GrayImage LoadImage(std::size_t i) const override { return sequence_.LoadImage(i); }
  const PinholeIntrinsics& Intrinsics() const override { return sequence_.Intrinsics(); }
  const std::vector<PoseSample>& VehiclePoses() const override { return poses_; }
  Rigid3d VehicleFromCamera() const override { return Rigid3d::Identity(); }
  GeoOrigin Origin() const override { return {}; }
  std::string FrameConvention() const override { return "kitti_odometry"; }

 private:
  KittiOdometrySequence sequence_;
  fs::path path_;
  std::vector<PoseSample> poses_;
};

bool LooksLikeKittiRaw(const fs::path& dir) {
  return fs::is_directory(dir / "oxts") &&
         (fs::is_directory(dir / "image_00") || fs::is_directory(dir / "image_01") ||
          fs::is_directory(dir / "image_02") || fs::is_directory(dir / "image_03"));
}

bool LooksLikeKittiOdometry(const fs::path& dir) {
  return fs::is_directory(dir / "image_0") && fs::exists(dir / "times.txt") &&
         fs::exists(dir / "calib.txt");
}

// A dataset root holding exactly one raw drive, up to two levels down
// (<root>/<date>/<date>_drive_NNNN_sync).
std::optional<fs::path> SingleRawDriveBelow(const fs::path& root) {
  std::vector<fs::path> found;
  std::error_code error;
  for (fs::recursive_directory_iterator it(root, error), end; !error && it != end;
       it.increment(error)) {
    if (it.depth() > 2) {
      it.disable_recursion_pending();
      continue;
    }
    if (it->is_directory() && LooksLikeKittiRaw(it->path())) {
      found.push_back(it->path());
      it.disable_recursion_pending();
    }
  }
  if (found.size() == 1) return found.front();
  return std::nullopt;
}

}  // namespace

const char* ToString(ReplayLayout layout) {
  switch (layout) {
    case ReplayLayout::kKittiRaw:
      return "KITTI raw drive";
    case ReplayLayout::kGeneratedDrive:
      return "generated drive (KITTI raw layout)";
    case ReplayLayout::kKittiOdometry:
      return "KITTI odometry sequence";
    case ReplayLayout::kRecording:
      return "edgecarved recording";
  }
  return "unknown";
}

std::unique_ptr<ReplayDataset> OpenReplayDataset(const fs::path& path) {
  if (!fs::is_directory(path)) throw InputError(path.string(), "replay path is not a directory");
  if (LooksLikeRecording(path)) return OpenRecordingDataset(path);
  fs::path dir = path;
  if (!LooksLikeKittiRaw(dir) && !LooksLikeKittiOdometry(dir)) {
    if (const auto below = SingleRawDriveBelow(dir)) dir = *below;
  }
  if (LooksLikeKittiRaw(dir)) {
    KittiRawOptions options;
    options.skip_bad_oxts_records = true;
    KittiRawDrive drive = KittiRawDrive::Open(dir, options);
    for (const std::string& skipped : drive.SkippedOxtsRecords()) {
      EC_LOG(kWarning, "replay") << "skipped OXTS record " << skipped;
    }
    const ReplayLayout layout =
        fs::exists(dir / "gt_mesh.ply") ? ReplayLayout::kGeneratedDrive : ReplayLayout::kKittiRaw;
    return std::make_unique<KittiRawDataset>(std::move(drive), layout);
  }
  if (LooksLikeKittiOdometry(dir)) {
    return std::make_unique<KittiOdometryDataset>(KittiOdometrySequence::Open(dir), dir);
  }
  throw InputError(path.string(),
                   "not a replay drive: expected a KITTI raw drive (image_0X/ and oxts/), a folder "
                   "holding exactly one such drive, a KITTI odometry sequence (image_0/, "
                   "times.txt, calib.txt) or a recording of edgecarved --record (recording.txt)");
}

DurationNs ReplayClock::TimeUntilDue(TimestampNs recorded_time) {
  if (rate_ == ReplayRate::kMax) return 0;
  std::call_once(anchor_once_, [this] {
    wall_anchor_ = MonotonicNowNs();
    if (anchor_realtime_ns_ > 0) wall_anchor_ -= RealtimeNowNs() - anchor_realtime_ns_;
  });
  const auto offset = static_cast<DurationNs>(
      static_cast<double>(recorded_time - first_recorded_time_) / time_scale_);
  return wall_anchor_ + offset - MonotonicNowNs();
}

bool ReplayClock::Missed(TimestampNs recorded_time, DurationNs late_ns) {
  if (rate_ == ReplayRate::kMax || anchor_realtime_ns_ <= 0) return false;
  return TimeUntilDue(recorded_time) < -late_ns;
}

bool ReplayClock::WaitUntilDue(TimestampNs recorded_time, DurationNs timeout_ns,
                               const std::atomic<bool>& stop) {
  const TimestampNs give_up = MonotonicNowNs() + std::max<DurationNs>(timeout_ns, 0);
  constexpr DurationNs kSlice = 10 * kNanosPerMilli;
  for (;;) {
    const DurationNs remaining = TimeUntilDue(recorded_time);
    if (remaining <= 0) return true;
    const DurationNs until_give_up = give_up - MonotonicNowNs();
    if (until_give_up <= 0 || stop.load(std::memory_order_relaxed)) return false;
    std::this_thread::sleep_for(
        std::chrono::nanoseconds(std::min({remaining, until_give_up, kSlice})));
  }
}

ReplayCameraSource::ReplayCameraSource(std::shared_ptr<const ReplayDataset> dataset,
                                       std::shared_ptr<ReplayClock> clock)
    : dataset_(std::move(dataset)), clock_(std::move(clock)) {}

std::string ReplayCameraSource::Name() const { return "replay:" + dataset_->Path().string(); }

std::string ReplayCameraSource::Open() {
  if (state_ != State::kClosed) return Name() + ": already open";
  state_ = State::kOpen;
  return {};
}

std::string ReplayCameraSource::Configure() {
  if (state_ != State::kOpen) return Name() + ": configure before open";
  state_ = State::kConfigured;
  return {};
}

std::string ReplayCameraSource::Start() {
  if (state_ != State::kConfigured) return Name() + ": start before configure";
  stop_.store(false);
  state_ = State::kStreaming;
  return {};
}

void ReplayCameraSource::Stop() {
  stop_.store(true);
  if (state_ == State::kStreaming) state_ = State::kConfigured;
}

ReadStatus ReplayCameraSource::Read(Frame* frame, DurationNs timeout_ns) {
  if (state_ != State::kStreaming) return ReadStatus::kLost;
  while (next_ < dataset_->NumFrames()) {
    const TimestampNs t = dataset_->FrameTime(next_);
    if (clock_->Missed(t, kMissedFrameNs)) {  // a live camera would not deliver it now
      ++next_;
      continue;
    }
    if (!clock_->WaitUntilDue(t, timeout_ns, stop_)) return ReadStatus::kTimeout;
    const std::size_t index = next_++;
    try {
      frame->image = dataset_->LoadImage(index);
    } catch (const InputError& error) {
      counters_.bad_input.fetch_add(1, std::memory_order_relaxed);
      EC_LOG(kWarning, "replay") << "skipping frame " << dataset_->FrameSequence(index) << ": "
                                 << error.what();
      continue;
    }
    frame->time_ns = t;
    frame->sequence = dataset_->FrameSequence(index);
    counters_.delivered.fetch_add(1, std::memory_order_relaxed);
    return ReadStatus::kOk;
  }
  return ReadStatus::kEndOfStream;
}

ReplayPoseSource::ReplayPoseSource(std::shared_ptr<const ReplayDataset> dataset,
                                   std::shared_ptr<ReplayClock> clock)
    : dataset_(std::move(dataset)), clock_(std::move(clock)) {}

std::string ReplayPoseSource::Name() const { return "replay-poses:" + dataset_->Path().string(); }

std::string ReplayPoseSource::Start() {
  stop_.store(false);
  started_ = true;
  return {};
}

void ReplayPoseSource::Stop() {
  stop_.store(true);
  started_ = false;
}

ReadStatus ReplayPoseSource::Read(PoseSample* sample, DurationNs timeout_ns) {
  if (!started_) return ReadStatus::kLost;
  const auto& poses = dataset_->VehiclePoses();
  while (next_ < poses.size() && clock_->Missed(poses[next_].time_ns, kMissedPoseNs)) ++next_;
  if (next_ >= poses.size()) return ReadStatus::kEndOfStream;
  if (!clock_->WaitUntilDue(poses[next_].time_ns, timeout_ns, stop_)) return ReadStatus::kTimeout;
  *sample = poses[next_++];
  counters_.delivered.fetch_add(1, std::memory_order_relaxed);
  return ReadStatus::kOk;
}

std::optional<GeoOrigin> ReplayPoseSource::Origin() const {
  const GeoOrigin origin = dataset_->Origin();
  if (!origin.valid) return std::nullopt;
  return origin;
}

}  // namespace edgecarve
