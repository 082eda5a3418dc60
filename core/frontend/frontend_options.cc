#include "core/frontend/frontend_options.h"

#include <cmath>

namespace edgecarve {
namespace {

// Validity predicates shared by every Check() below (NaN fails all of them).
bool Finite(double v) { return std::isfinite(v); }
bool Positive(double v) { return Finite(v) && v > 0.0; }
bool NonNegative(double v) { return Finite(v) && v >= 0.0; }
// Angles in degrees in [0, 90).
bool AcuteDeg(double v) { return NonNegative(v) && v < 90.0; }

std::string Prefixed(const char* prefix, const std::string& reason) {
  return reason.empty() ? reason : std::string(prefix) + reason;
}

}  // namespace

const char* ToString(DetectorKind kind) {
  switch (kind) {
    case DetectorKind::kEdgePoints:
      return "edge_points";
    case DetectorKind::kHarris:
      return "harris";
    case DetectorKind::kFast:
      return "fast";
  }
  return "unknown";
}

std::string EdgePointOptions::Check() const {
  if (blur_kernel_px < 1 || blur_kernel_px % 2 == 0) return "blur_kernel_px must be odd and >= 1";
  if (!Positive(blur_sigma_px)) return "blur_sigma_px must be > 0";
  if (!Positive(canny_high)) return "canny_high must be > 0";
  if (!(Positive(canny_low_ratio) && canny_low_ratio <= 1.0)) {
    return "canny_low_ratio must be in (0, 1]";
  }
  if (chain_step_px < 1) return "chain_step_px must be >= 1";
  if (min_chain_length_px < 1) return "min_chain_length_px must be >= 1";
  return {};
}

std::string CornerOptions::Check() const {
  if (max_corners < 1) return "max_corners must be >= 1";
  if (!(Positive(harris_quality) && harris_quality < 1.0)) {
    return "harris_quality must be in (0, 1)";
  }
  if (!NonNegative(harris_min_distance_px)) return "harris_min_distance_px must be >= 0";
  if (harris_block_size_px < 2) return "harris_block_size_px must be >= 2";
  if (!(Positive(harris_k) && harris_k < 0.25)) return "harris_k must be in (0, 0.25)";
  if (fast_threshold < 1 || fast_threshold > 254) return "fast_threshold must be in [1, 254]";
  return {};
}

std::string KltOptions::Check() const {
  if (window_px < 3 || window_px % 2 == 0) return "window_px must be odd and >= 3";
  if (max_level < 0 || max_level > 8) return "max_level must be in [0, 8]";
  if (predicted_max_level < 0 || predicted_max_level > max_level) {
    return "predicted_max_level must be in [0, max_level]";
  }
  if (max_iterations < 1) return "max_iterations must be >= 1";
  if (!Positive(epsilon_px)) return "epsilon_px must be > 0";
  if (!NonNegative(min_eigen_threshold)) return "min_eigen_threshold must be >= 0";
  if (!Positive(forward_backward_max_px)) return "forward_backward_max_px must be > 0";
  if (!(forward_backward_along_edge_factor >= 1.0) ||
      !std::isfinite(forward_backward_along_edge_factor)) {
    return "forward_backward_along_edge_factor must be finite and >= 1";
  }
  return {};
}

std::string TrackFilterOptions::Check() const {
  if (!Positive(max_epipolar_distance_px)) return "max_epipolar_distance_px must be > 0";
  if (!NonNegative(min_displacement_px)) return "min_displacement_px must be >= 0";
  if (min_track_length < 2) return "min_track_length must be >= 2 observations";
  if (max_track_length != 0 && max_track_length < min_track_length) {
    return "max_track_length must be 0 or >= min_track_length";
  }
  if (!NonNegative(min_epipolar_baseline_m)) return "min_epipolar_baseline_m must be >= 0";
  if (!AcuteDeg(min_edge_epipolar_angle_deg)) {
    return "min_edge_epipolar_angle_deg must be in [0, 90)";
  }
  if (!NonNegative(min_track_spacing_px)) return "min_track_spacing_px must be >= 0";
  if (!NonNegative(border_px)) return "border_px must be >= 0";
  return {};
}

std::string EstimationOptions::Check() const {
  if (max_iterations < 1) return "max_iterations must be >= 1";
  if (!Positive(convergence_step_m)) return "convergence_step_m must be > 0";
  if (!Positive(max_mean_reprojection_px)) return "max_mean_reprojection_px must be > 0";
  if (!Positive(max_range_m)) return "max_range_m must be > 0";
  if (!(Positive(min_depth_m) && min_depth_m < max_range_m)) {
    return "min_depth_m must be in (0, max_range_m)";
  }
  if (!AcuteDeg(min_triangulation_angle_deg)) {
    return "min_triangulation_angle_deg must be in [0, 90)";
  }
  if (!Positive(min_baseline_m)) return "min_baseline_m must be > 0";
  if (!Positive(pixel_sigma_px)) return "pixel_sigma_px must be > 0";
  if (!(Finite(along_edge_sigma_factor) && along_edge_sigma_factor >= 1.0)) {
    return "along_edge_sigma_factor must be >= 1";
  }
  if (!(max_position_sigma_m > 0.0)) return "max_position_sigma_m must be > 0 (inf: off)";
  return {};
}

std::string FrontendOptions::Check() const {
  if (keyframe_period < 1) return "keyframe_period must be >= 1";
  if (auto r = Prefixed("edge_points.", edge_points.Check()); !r.empty()) return r;
  if (auto r = Prefixed("corners.", corners.Check()); !r.empty()) return r;
  if (auto r = Prefixed("klt.", klt.Check()); !r.empty()) return r;
  if (auto r = Prefixed("filters.", filters.Check()); !r.empty()) return r;
  if (auto r = Prefixed("estimation.", estimation.Check()); !r.empty()) return r;
  if (max_active_tracks < 1) return "max_active_tracks must be >= 1";
  if (num_threads < 1 || num_threads > 256) return "num_threads must be in [1, 256]";
  if (!(Positive(budget_tracking_share) && budget_tracking_share <= 1.0)) {
    return "budget_tracking_share must be in (0, 1]";
  }
  return {};
}

}  // namespace edgecarve
