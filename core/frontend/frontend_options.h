// Every tunable of the edge-point front-end, with its default and unit.
//
// Defaults follow the paper (Romanoni & Matteucci, IROS 2015) where it states a
// value, else the reference code; docs/FRONTEND.md lists where and why they
// differ. Check() returns an empty string when every field is valid.
#pragma once

#include <string>

namespace edgecarve {

enum class DetectorKind {
  kEdgePoints,  // Canny edges downsampled along their chains (the paper's method)
  kHarris,      // cv::goodFeaturesToTrack with the Harris score
  kFast,        // FAST corners with non-maximum suppression
};

const char* ToString(DetectorKind kind);

struct EdgePointOptions {
  // Reference code: 7 px, sqrt(2), 30. Lighter smoothing and a lower threshold
  // keep more edges; the tracking and estimation tests, not the threshold,
  // decide which of them become points (docs/FRONTEND.md).
  int blur_kernel_px = 5;        // Gaussian blur kernel before Canny, odd, pixels; 1 = none
  double blur_sigma_px = 1.0;    // Gaussian sigma, pixels
  double canny_high = 10.0;      // Canny high hysteresis threshold, grey levels (Sobel 3x3)
  double canny_low_ratio = 0.4;  // low threshold = ratio * high, (0, 1]
  int chain_step_px = 10;        // T_edges: keep every n-th pixel along each chain, pixels
  int min_chain_length_px = 10;  // chains shorter than this are ignored (noise), pixels

  void Check() const;  // throws OptionError
};

struct CornerOptions {
  int max_corners = 8000;               // Harris: at most this many per keyframe
  double harris_quality = 0.001;        // Harris: fraction of the best corner's score
  double harris_min_distance_px = 2.0;  // Harris: minimum corner spacing, pixels
  int harris_block_size_px = 3;         // Harris: averaging block, pixels
  double harris_k = 0.04;               // Harris: free parameter of the score
  int fast_threshold = 25;              // FAST: intensity difference, grey levels

  void Check() const;  // throws OptionError
};

struct KltOptions {
  // Reference code: 31 px, 4 levels, 30 iterations, eps 0.1. Starting from the
  // pose-predicted pixel, a small window and few iterations keep the points
  // and their accuracy at a small fraction of the cost; larger windows are
  // less accurate on the ground-truth drive (docs/FRONTEND.md).
  int window_px = 9;  // square search window, pixels, odd
  int max_level = 3;  // pyramid levels above the base image
  // Levels above the base image searched for a track whose start is
  // predicted from its depth (two or more measurements): that start is within
  // a few pixels, and the coarse levels, needed for a track's first step
  // (rotation-only prediction), there mostly pull KLT into wrong minima
  // (docs/FRONTEND.md). <= max_level.
  int predicted_max_level = 1;
  int max_iterations = 7;             // per level
  double epsilon_px = 0.03;           // stop when the update is below this, pixels
  double min_eigen_threshold = 1e-4;  // OpenCV's minEigThreshold: reject flat windows
  // Start KLT at the pixel predicted from the known poses (depth from the last
  // two measurements; rotation only for a track's first step) instead of at
  // the previous position: fewer iterations and fewer wrong minima.
  bool predict_from_poses = true;
  // Track back and compare with the start: a match that does not return is
  // a wrong minimum (occlusion, repeated edge), which no later test sees.
  bool forward_backward_check = true;
  double forward_backward_max_px = 0.8;  // largest allowed forward-backward error, pixels
  // For an edge-point the error along its edge (the aperture direction, where
  // KLT is poorly held) counts this many times less; 1 = isotropic. >= 1.
  double forward_backward_along_edge_factor = 3.0;

  void Check() const;  // throws OptionError
};

struct TrackFilterOptions {
  double max_epipolar_distance_px =
      20.0;                          // eps_e: a match farther from its epipolar line is dropped
  double min_displacement_px = 5.0;  // d_min: a per-frame motion below this ends the track
  // l_min, observations; shorter ended tracks are discarded. The paper's
  // T_k (5) stands in for a parallax test; the uncertainty test of
  // EstimationOptions is that test, so a track that ends early still gives a
  // point when its geometry allows (docs/FRONTEND.md: more points, and more
  // accurate ones, on both drives).
  int min_track_length = 2;
  // A live track reaching this many observations at a keyframe is ended and
  // estimated there; 0 = never. The default (T_k + 1) makes a track span one
  // keyframe interval: over longer spans the relative error of KITTI's OXTS
  // poses (a few cm) costs more than a pixel (docs/FRONTEND.md).
  int max_track_length = 6;
  double min_epipolar_baseline_m = 1e-3;  // below this baseline F is undefined: check skipped
  // An edge-point whose edge runs within this angle of its epipolar line
  // (predicted from the last camera motion) is not started: KLT can slide
  // along such an edge without any epipolar error, which biases the depth.
  // 0 = off (the default: on KITTI it removes a quarter of the points; the
  // aperture model of EstimationOptions treats the same case gradually and
  // keeps more points at the same accuracy); corners are never tested.
  double min_edge_epipolar_angle_deg = 0.0;
  double min_track_spacing_px = 3.0;  // no new point this close to an active track, pixels
  double border_px = 2.0;             // matches closer than this to the border are lost

  void Check() const;  // throws OptionError
};

struct EstimationOptions {
  int max_iterations = 50;                // N_GN
  double convergence_step_m = 1e-6;       // stop when the Gauss-Newton step is below this, m
  double max_mean_reprojection_px = 2.0;  // eps_GN: mean per-measurement error bound, pixels
  double max_range_m = 40.0;              // drop points farther than this from every camera, m
  double min_depth_m = 0.1;               // drop points closer than this to (or behind) a camera, m
  double min_triangulation_angle_deg = 1.0;  // largest angle between any two rays, degrees
  double min_baseline_m = 1e-3;  // camera centres closer than this give no depth: degenerate, m
  // First-order uncertainty test: with measurements of pixel_sigma_px noise
  // across the edge and along_edge_sigma_factor times that along it (the
  // aperture problem: KLT on an edge is poorly held along the edge), the
  // position's standard deviation along its worst direction (mostly depth)
  // must not exceed max_position_sigma_m. It removes distant points seen over
  // a short baseline and points whose edge runs nearly along its epipolar
  // line, whose depth the track barely constrains. Corners are isotropic.
  double pixel_sigma_px = 0.3;           // assumed KLT noise across an edge, pixels
  double along_edge_sigma_factor = 3.0;  // noise along an edge / across it, >= 1; 1 = isotropic
  // m; infinity: off. 0.16 m keeps the point cloud within 0.5 m of the
  // surface (docs/FRONTEND.md), but the mesh gains from the farther, less
  // certain points: their rays still carve the right free space and the
  // surface reaches farther (KITTI sample end to end: Velodyne-to-mesh mean
  // 0.27 m with 1.0 m against 0.57 m with 0.16 m; docs/CARVING.md).
  double max_position_sigma_m = 1.0;
  // Gauss-Newton weights each edge-point measurement with the same model
  // (along-edge residuals count 1 / along_edge_sigma_factor^2): KLT sliding
  // along an edge then moves the estimate along the 3D edge, which stays on
  // the surface, instead of in depth. false: the paper's plain pixel cost.
  bool weighted_refinement = false;

  void Check() const;  // throws OptionError
};

struct FrontendOptions {
  DetectorKind detector = DetectorKind::kEdgePoints;
  int keyframe_period = 5;  // T_k: a keyframe every n frames (extraction + estimation)
  EdgePointOptions edge_points;
  CornerOptions corners;
  KltOptions klt;
  TrackFilterOptions filters;
  EstimationOptions estimation;
  int max_active_tracks = 20000;  // hard cap on tracked points, independent of the budget
  int num_threads = 2;            // estimation threads; results do not depend on it
  // Share of the per-frame budget the tracking stage may use before the
  // budget policy caps tracks (the rest is kept for extraction/estimation).
  double budget_tracking_share = 0.7;

  void Check() const;  // throws OptionError
};

}  // namespace edgecarve
