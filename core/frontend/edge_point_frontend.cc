#include "core/frontend/edge_point_frontend.h"

#include <opencv2/video/tracking.hpp>
#include <time.h>

#include <stdexcept>
#include <string>

#include "core/common/error.h"
#include "core/common/options.h"
#include "core/frontend/frontend_impl.h"

namespace edgecarve {

FrontendStats& FrontendStats::operator+=(const FrontendStats& from) {
  FrontendStats* to = this;
  EDGECARVE_FRONTEND_STATS_FIELDS(EDGECARVE_STATS_ADD)
  return *this;
}

FrontendTimings& FrontendTimings::operator+=(const FrontendTimings& from) {
  FrontendTimings* to = this;
  EDGECARVE_FRONTEND_TIMINGS_FIELDS(EDGECARVE_STATS_ADD)
  return *this;
}

StageClock StageClock::Now() {
  StageClock clock;
  clock.wall_ns = MonotonicNowNs();
  timespec cpu{};
  // CLOCK_PROCESS_CPUTIME_ID cannot fail on Linux; a failure leaves 0 (no CPU figure).
  if (clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &cpu) == 0) {
    clock.cpu_ns = static_cast<DurationNs>(cpu.tv_sec) * kNanosPerSecond + cpu.tv_nsec;
  }
  return clock;
}

EdgePointFrontend::EdgePointFrontend(const FrontendOptions& options,
                                     const PinholeIntrinsics& intrinsics) {
  options.Check();
  CheckSection("intrinsics", intrinsics);
  impl_ = std::make_unique<Impl>(options, intrinsics);
}

EdgePointFrontend::~EdgePointFrontend() = default;
EdgePointFrontend::EdgePointFrontend(EdgePointFrontend&&) noexcept = default;
EdgePointFrontend& EdgePointFrontend::operator=(EdgePointFrontend&&) noexcept = default;

const FrontendOptions& EdgePointFrontend::Options() const { return impl_->options; }
const FrontendStats& EdgePointFrontend::Totals() const { return impl_->totals; }
const FrontendTimings& EdgePointFrontend::TotalTimings() const { return impl_->total_timings; }
int EdgePointFrontend::ActiveTracks() const { return static_cast<int>(impl_->active.size()); }

std::vector<Eigen::Vector2f> EdgePointFrontend::TrackedPixels() const {
  std::vector<Eigen::Vector2f> pixels;
  pixels.reserve(impl_->active.size());
  for (const Track& track : impl_->active) {
    if (!track.observations.empty()) pixels.push_back(track.observations.back().pixel);
  }
  return pixels;
}

void EdgePointFrontend::Impl::Validate(const Frame& frame, const Rigid3d& world_from_camera) const {
  const std::string where = "frontend frame " + std::to_string(frame.sequence);
  if (frame.image.width != intrinsics.width || frame.image.height != intrinsics.height ||
      frame.image.pixels.size() != static_cast<std::size_t>(intrinsics.width) *
                                       static_cast<std::size_t>(intrinsics.height)) {
    throw InputError(where, "image is " + std::to_string(frame.image.width) + "x" +
                                std::to_string(frame.image.height) + ", intrinsics expect " +
                                std::to_string(intrinsics.width) + "x" +
                                std::to_string(intrinsics.height));
  }
  if (last_sequence && frame.sequence <= *last_sequence) {
    throw InputError(where,
                     "sequence not increasing (previous " + std::to_string(*last_sequence) + ")");
  }
  if (!IsValidRigid(world_from_camera))
    throw InputError(where, "pose is not a finite rigid transform");
}

FrontendResult EdgePointFrontend::ProcessFrame(const Frame& frame, const Rigid3d& world_from_camera,
                                               DurationNs budget_ns) {
  Impl& s = *impl_;
  s.Validate(frame, world_from_camera);
  const StageClock start = StageClock::Now();
  FrontendResult result;
  result.stats.frames = 1;
  result.stats.tracks_in = static_cast<int>(s.active.size());
  s.last_sequence = frame.sequence;

  CameraRecord record;
  record.camera.id = frame.sequence;
  record.camera.time_ns = frame.time_ns;
  record.camera.world_from_camera = world_from_camera;
  record.camera_from_world = world_from_camera.inverse();
  s.cameras[frame.sequence] = record;

  std::vector<cv::Mat> pyramid;
  const cv::Mat image(frame.image.height, frame.image.width, CV_8UC1,
                      const_cast<std::uint8_t*>(frame.image.data()));
  const cv::Size window(s.options.klt.window_px, s.options.klt.window_px);
  // tryReuseInputImage = false: the pyramid outlives the caller's frame.
  cv::buildOpticalFlowPyramid(image, pyramid, window, s.options.klt.max_level, true,
                              cv::BORDER_REFLECT_101, cv::BORDER_CONSTANT, false);
  StageClock::Now().AddSince(start, &result.timings.pyramid_ns, &result.timings.pyramid_cpu_ns);
  s.last_pyramid_ns = result.timings.pyramid_ns;

  if (s.previous_camera && !s.active.empty()) {
    s.TrackActive(pyramid, frame, world_from_camera, budget_ns, &result);
  }

  const bool keyframe = s.frame_count % static_cast<std::uint64_t>(s.options.keyframe_period) == 0;
  ++s.frame_count;
  if (keyframe) {
    result.stats.keyframes = 1;
    const StageClock before_estimation = StageClock::Now();
    s.EndLongTracks(&result.stats);
    result.update = s.EstimatePending(&result.stats);
    const StageClock before_extraction = StageClock::Now();
    before_extraction.AddSince(before_estimation, &result.timings.estimation_ns,
                               &result.timings.estimation_cpu_ns);
    s.ExtractNew(frame, budget_ns, start.wall_ns, &result);
    StageClock::Now().AddSince(before_extraction, &result.timings.extraction_ns,
                               &result.timings.extraction_cpu_ns);
    s.PruneCameras();
  }

  s.previous_pyramid = std::move(pyramid);
  s.previous_camera = frame.sequence;
  s.previous_world_from_camera = world_from_camera;
  result.stats.tracks_out = static_cast<int>(s.active.size());
  StageClock::Now().AddSince(start, &result.timings.total_ns, &result.timings.total_cpu_ns);
  s.totals += result.stats;
  s.total_timings += result.timings;
  return result;
}

MapUpdate EdgePointFrontend::Finish() {
  Impl& s = *impl_;
  const StageClock start = StageClock::Now();
  FrontendStats stats;
  std::vector<Track> live = std::move(s.active);
  s.active.clear();
  for (Track& track : live) s.EndTrack(std::move(track), &stats);
  MapUpdate update = s.EstimatePending(&stats);
  s.PruneCameras();
  FrontendTimings timings;
  StageClock::Now().AddSince(start, &timings.estimation_ns, &timings.estimation_cpu_ns);
  timings.total_ns = timings.estimation_ns;
  timings.total_cpu_ns = timings.estimation_cpu_ns;
  s.totals += stats;
  s.total_timings += timings;
  return update;
}

}  // namespace edgecarve
