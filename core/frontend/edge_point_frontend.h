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
#include "core/common/stats_fields.h"
#include "core/common/time.h"
#include "core/frontend/frontend_options.h"

namespace edgecarve {

// Counts of one frame (or, from Totals(), summed over all frames so far).
// Listed once (core/common/stats_fields.h); every field sums.
#define EDGECARVE_FRONTEND_STATS_FIELDS(X)                                                 \
  X(int, frames, kSum, "frames processed (1 per ProcessFrame)")                            \
  X(int, keyframes, kSum, "keyframes among them")                                          \
  /* Tracking. */                                                                          \
  X(int, tracks_in, kSum, "active tracks entering the frame")                              \
  X(int, tracked, kSum, "matches that passed every filter")                                \
  X(int, lost_klt, kSum, "KLT failure or left the image")                                  \
  X(int, rejected_forward_backward, kSum, "forward-backward error too large")              \
  X(int, rejected_epipolar, kSum, "farther than eps_e from the epipolar line")             \
  X(int, ended_small_motion, kSum, "moved less than d_min")                                \
  X(int, ended_max_length, kSum, "live tracks ended at max_track_length")                  \
  X(int, discarded_short, kSum, "ended tracks shorter than l_min")                         \
  /* Extraction (keyframes). */                                                            \
  X(int, extracted, kSum, "detector candidates")                                           \
  X(int, rejected_near_track, kSum, "too close to an active track or the border")          \
  X(int, rejected_edge_along_epipolar, kSum, "edge nearly parallel to its epipolar line")  \
  X(int, new_tracks, kSum, "tracks started")                                               \
  /* Estimation (keyframes and Finish). */                                                 \
  X(int, estimated, kSum, "tracks sent to estimation")                                     \
  X(int, rejected_non_finite, kSum, "NaN/inf in a measurement, a pose or the solution")    \
  X(int, rejected_degenerate, kSum, "too few observations or degenerate geometry")         \
  X(int, rejected_small_angle, kSum, "triangulation angle below the minimum")              \
  X(int, rejected_behind_camera, kSum,                                                     \
    "closer than min_depth_m to (or behind) an observing camera")                          \
  X(int, rejected_too_far, kSum, "beyond max_range_m from every observing camera")         \
  X(int, rejected_reprojection, kSum, "mean reprojection error above the bound")           \
  X(int, rejected_uncertain, kSum, "position sigma above estimation.max_position_sigma_m") \
  X(int, accepted, kSum, "points emitted")                                                 \
  /* Budget and caps. */                                                                   \
  X(int, cut_tracks_budget, kSum, "active tracks dropped by the time budget")              \
  X(int, cut_new_points_budget, kSum, "candidates not started because of the time budget") \
  X(int, cut_new_points_cap, kSum, "candidates not started because of max_active_tracks")  \
  X(int, extraction_skipped_budget, kSum, "keyframes whose detection the budget skipped")  \
  X(int, tracks_out, kSum, "active tracks after the frame")

struct FrontendStats {
  EDGECARVE_FRONTEND_STATS_FIELDS(EDGECARVE_STATS_MEMBER)

  FrontendStats& operator+=(const FrontendStats& other);
};

// Wall time of each stage, and the process CPU time (every thread of the
// process, OpenCV's and the estimation threads included) during it: on a
// loaded machine the wall time grows with the load, the CPU time much less.
// Other threads of the calling process count too, so the CPU figures are
// exact only where the front-end runs alone (the benchmark). Every field sums.
#define EDGECARVE_FRONTEND_TIMINGS_FIELDS(X)                                           \
  X(DurationNs, pyramid_ns, kSum, "image pyramid (with derivatives)")                  \
  X(DurationNs, tracking_ns, kSum, "KLT (and the backward pass when enabled)")         \
  X(DurationNs, filtering_ns, kSum, "epipolar / motion filters and track bookkeeping") \
  X(DurationNs, extraction_ns, kSum, "detector, spacing test, new tracks")             \
  X(DurationNs, estimation_ns, kSum, "triangulation + Gauss-Newton + MapUpdate")       \
  X(DurationNs, total_ns, kSum, "the whole call")                                      \
  X(DurationNs, pyramid_cpu_ns, kSum, "process CPU time of the same stages")           \
  X(DurationNs, tracking_cpu_ns, kSum, "")                                             \
  X(DurationNs, filtering_cpu_ns, kSum, "")                                            \
  X(DurationNs, extraction_cpu_ns, kSum, "")                                           \
  X(DurationNs, estimation_cpu_ns, kSum, "")                                           \
  X(DurationNs, total_cpu_ns, kSum, "")

struct FrontendTimings {
  EDGECARVE_FRONTEND_TIMINGS_FIELDS(EDGECARVE_STATS_MEMBER)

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
  // The pixel of every live track in the latest frame (for display).
  std::vector<Eigen::Vector2f> TrackedPixels() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace edgecarve
