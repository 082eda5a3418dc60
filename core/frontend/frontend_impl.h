// Private state of EdgePointFrontend, shared by its .cc files only (it holds
// OpenCV types, so the public header must never include it).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include "core/frontend/edge_point_frontend.h"

namespace edgecarve {

// Types internal to the front-end library live in frontend_internal so that
// no other library's same-named type can clash with them (one definition
// rule; the EDGECARVE_ODR_CHECK build verifies it). The using-declarations
// below serve the front-end .cc files only.
namespace frontend_internal {

// Wall and process CPU clocks read together, for FrontendTimings.
struct StageClock {
  TimestampNs wall_ns = 0;
  DurationNs cpu_ns = 0;

  static StageClock Now();
  // Adds the time since `start` to a wall / CPU pair of FrontendTimings.
  void AddSince(const StageClock& start, DurationNs* wall, DurationNs* cpu) const {
    *wall += wall_ns - start.wall_ns;
    *cpu += cpu_ns - start.cpu_ns;
  }
};

struct TrackObservation {
  CameraId camera = 0;
  Eigen::Vector2f pixel = Eigen::Vector2f::Zero();
};

struct Track {
  std::uint64_t id = 0;  // creation order; fixes the order of everything downstream
  std::vector<TrackObservation> observations;
  // Unit normal of the edge at extraction (the image gradient direction);
  // zero for corners. Kept for the whole track: over one keyframe interval
  // the edge turns in the image by far less than the aperture model's
  // tolerance.
  Eigen::Vector2f edge_normal = Eigen::Vector2f::Zero();
};

struct CameraRecord {
  MapCamera camera;
  Rigid3d camera_from_world = Rigid3d::Identity();
  bool sent = false;
};

}  // namespace frontend_internal

using frontend_internal::CameraRecord;
using frontend_internal::StageClock;
using frontend_internal::Track;
using frontend_internal::TrackObservation;

struct EdgePointFrontend::Impl {
  Impl(const FrontendOptions& o, const PinholeIntrinsics& k) : options(o), intrinsics(k) {}

  void Validate(const Frame& frame, const Rigid3d& world_from_camera) const;
  // Tracking stage: budget cap, KLT on the two pyramids, filters.
  void TrackActive(const std::vector<cv::Mat>& pyramid, const Frame& frame,
                   const Rigid3d& world_from_camera, DurationNs budget_ns, FrontendResult* result);
  // Keyframe extraction of new tracks on the current frame.
  void ExtractNew(const Frame& frame, DurationNs budget_ns, TimestampNs call_start_ns,
                  FrontendResult* result);
  // Ends live tracks that reached max_track_length.
  void EndLongTracks(FrontendStats* stats);
  // Estimates every pending ended track and builds the update.
  MapUpdate EstimatePending(FrontendStats* stats);
  // Moves a track out of the active set: to estimation when long enough.
  void EndTrack(Track&& track, FrontendStats* stats);
  void PruneCameras();
  // Initial KLT guess for a track in the camera camera_from_world;
  // *from_depth tells whether it used the track's depth (two measurements).
  Eigen::Vector2f PredictPixel(const Track& track, const Rigid3d& camera_from_world,
                               bool* from_depth) const;
  int TrackBudget(DurationNs budget_ns, DurationNs pyramid_ns) const;

  FrontendOptions options;
  PinholeIntrinsics intrinsics;

  std::vector<Track> active;                 // ascending id
  std::vector<Track> ended;                  // waiting for the next keyframe's estimation
  std::map<CameraId, CameraRecord> cameras;  // poses still referenced by some track

  std::vector<cv::Mat> previous_pyramid;
  std::optional<CameraId> previous_camera;
  Rigid3d previous_world_from_camera = Rigid3d::Identity();
  std::optional<std::uint64_t> last_sequence;

  std::uint64_t frame_count = 0;
  std::uint64_t next_track_id = 0;
  PointId next_point_id = 0;
  // Measured KLT cost per tracked point of the last tracked frame (0 until
  // measured); the budget policy's only model.
  double tracking_ns_per_track = 0.0;
  DurationNs last_pyramid_ns = 0;

  FrontendStats totals;
  FrontendTimings total_timings;
};

}  // namespace edgecarve
