// The edge-point front-end: per-frame KLT tracking with known poses, new
// points on keyframes, per-keyframe triangulation into a MapUpdate.
//
// Per frame: build the image pyramid once (kept as the previous pyramid for
// the next frame), track every active track, filter the matches (KLT status,
// border, optional forward-backward, epipolar distance, minimum motion). A
// rejected match ends its track. On a keyframe (every keyframe_period frames,
// the first frame included): estimate every track that ended since the last
// keyframe and every live track that reached filters.max_track_length (those
// end there), emit the accepted points with the cameras they reference that
// were not sent before, then detect new candidates away from active tracks.
// A track is estimated once, so a point is never emitted twice.
//
// Time budget (budget_ns > 0, see docs/FRONTEND.md): the tracking stage is
// capped to budget_tracking_share of the budget using the measured cost per
// track of previous frames, dropping the youngest tracks first (a dropped
// track long enough for estimation is ended and estimated, not lost); new
// candidates are capped so the next frame's tracking fits the same share,
// keeping an even subsample along the chains; estimation is never cut.
// Everything cut is counted in FrontendStats.
//
// Threading: one thread owns an EdgePointFrontend and makes every call;
// estimation fans out over options.num_threads short-lived threads and gives
// the same result for any thread count. OpenCV's own parallelism inside KLT
// and Canny follows cv::setNumThreads, which this class never changes.
#pragma once

#include <memory>
#include <optional>

#include "core/common/camera.h"
#include "core/common/image.h"
#include "core/common/map_input.h"
#include "core/common/pose.h"
#include "core/common/time.h"
#include "core/frontend/frontend_options.h"

namespace edgecarve {

// Counts of one frame (or, from Totals(), summed over all frames so far).
struct FrontendStats {
  int frames = 0;     // frames processed (1 per ProcessFrame)
  int keyframes = 0;  // keyframes among them
  // Tracking.
  int tracks_in = 0;                  // active tracks entering the frame
  int tracked = 0;                    // matches that passed every filter
  int lost_klt = 0;                   // KLT failure or left the image
  int rejected_forward_backward = 0;  // forward-backward error too large
  int rejected_epipolar = 0;          // farther than eps_e from the epipolar line
  int ended_small_motion = 0;         // moved less than d_min
  int ended_max_length = 0;           // live tracks ended at max_track_length
  int discarded_short = 0;            // ended tracks shorter than l_min
  // Extraction (keyframes).
  int extracted = 0;                     // detector candidates
  int rejected_near_track = 0;           // too close to an active track or the border
  int rejected_edge_along_epipolar = 0;  // edge nearly parallel to its epipolar line
  int new_tracks = 0;                    // tracks started
  // Estimation (keyframes and Finish).
  int estimated = 0;  // tracks sent to estimation
  int rejected_non_finite = 0;
  int rejected_degenerate = 0;
  int rejected_small_angle = 0;
  int rejected_behind_camera = 0;
  int rejected_too_far = 0;
  int rejected_reprojection = 0;
  int rejected_uncertain = 0;  // position sigma above estimation.max_position_sigma_m
  int accepted = 0;            // points emitted
  // Budget and caps.
  int cut_tracks_budget = 0;          // active tracks dropped by the time budget
  int cut_new_points_budget = 0;      // candidates not started because of the time budget
  int cut_new_points_cap = 0;         // candidates not started because of max_active_tracks
  int extraction_skipped_budget = 0;  // keyframes whose detection the budget skipped entirely
  int tracks_out = 0;                 // active tracks after the frame

  FrontendStats& operator+=(const FrontendStats& other);
};

// Wall time of each stage, and the process CPU time (every thread of the
// process, OpenCV's and the estimation threads included) during it: on a
// loaded machine the wall time grows with the load, the CPU time much less.
// Other threads of the calling process count too, so the CPU figures are
// exact only where the front-end runs alone (the benchmark).
struct FrontendTimings {
  DurationNs pyramid_ns = 0;     // image pyramid (with derivatives)
  DurationNs tracking_ns = 0;    // KLT (and the backward pass when enabled)
  DurationNs filtering_ns = 0;   // epipolar / motion filters and track bookkeeping
  DurationNs extraction_ns = 0;  // detector, spacing test, new tracks
  DurationNs estimation_ns = 0;  // triangulation + Gauss-Newton + MapUpdate
  DurationNs total_ns = 0;       // the whole call
  // Process CPU time of the same stages.
  DurationNs pyramid_cpu_ns = 0;
  DurationNs tracking_cpu_ns = 0;
  DurationNs filtering_cpu_ns = 0;
  DurationNs extraction_cpu_ns = 0;
  DurationNs estimation_cpu_ns = 0;
  DurationNs total_cpu_ns = 0;

  FrontendTimings& operator+=(const FrontendTimings& other);
};

struct FrontendResult {
  std::optional<MapUpdate> update;  // set on keyframes (possibly with no points)
  FrontendStats stats;
  FrontendTimings timings;
};

class EdgePointFrontend {
 public:
  // Throws OptionError when options or intrinsics fail Check().
  EdgePointFrontend(const FrontendOptions& options, const PinholeIntrinsics& intrinsics);
  ~EdgePointFrontend();
  EdgePointFrontend(const EdgePointFrontend&) = delete;
  EdgePointFrontend& operator=(const EdgePointFrontend&) = delete;
  EdgePointFrontend(EdgePointFrontend&&) noexcept;
  EdgePointFrontend& operator=(EdgePointFrontend&&) noexcept;

  // Frames must come in increasing sequence order with the intrinsics' size
  // and a valid pose; otherwise throws InputError and changes nothing.
  // budget_ns <= 0 means unlimited.
  FrontendResult ProcessFrame(const Frame& frame, const Rigid3d& world_from_camera,
                              DurationNs budget_ns = 0);

  // Ends every live track (end of a drive) and estimates all pending tracks.
  // The front-end can be fed again afterwards (new tracks start fresh).
  MapUpdate Finish();

  const FrontendOptions& Options() const;
  // Sums over every call so far (Finish's estimation included).
  const FrontendStats& Totals() const;
  const FrontendTimings& TotalTimings() const;
  int ActiveTracks() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace edgecarve
