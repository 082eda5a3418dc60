#include "core/frontend/frontend_options.h"

#include <cmath>

#include "core/common/options.h"

namespace edgecarve {
namespace {

// Angles in degrees in [0, 90) (Finite, Positive, NonNegative: core/common/options.h).
bool AcuteDeg(double v) { return NonNegative(v) && v < 90.0; }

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

void EdgePointOptions::Check() const {
  if (blur_kernel_px < 1 || blur_kernel_px % 2 == 0)
    throw BadOption("blur_kernel_px", blur_kernel_px, "must be odd and >= 1");
  if (!Positive(blur_sigma_px)) throw BadOption("blur_sigma_px", blur_sigma_px, "must be > 0");
  if (!Positive(canny_high)) throw BadOption("canny_high", canny_high, "must be > 0");
  if (!(Positive(canny_low_ratio) && canny_low_ratio <= 1.0)) {
    throw BadOption("canny_low_ratio", canny_low_ratio, "must be in (0, 1]");
  }
  if (chain_step_px < 1) throw BadOption("chain_step_px", chain_step_px, "must be >= 1");
  if (min_chain_length_px < 1)
    throw BadOption("min_chain_length_px", min_chain_length_px, "must be >= 1");
}

void CornerOptions::Check() const {
  if (max_corners < 1) throw BadOption("max_corners", max_corners, "must be >= 1");
  if (!(Positive(harris_quality) && harris_quality < 1.0)) {
    throw BadOption("harris_quality", harris_quality, "must be in (0, 1)");
  }
  if (!NonNegative(harris_min_distance_px))
    throw BadOption("harris_min_distance_px", harris_min_distance_px, "must be >= 0");
  if (harris_block_size_px < 2)
    throw BadOption("harris_block_size_px", harris_block_size_px, "must be >= 2");
  if (!(Positive(harris_k) && harris_k < 0.25))
    throw BadOption("harris_k", harris_k, "must be in (0, 0.25)");
  if (fast_threshold < 1 || fast_threshold > 254)
    throw BadOption("fast_threshold", fast_threshold, "must be in [1, 254]");
}

void KltOptions::Check() const {
  if (window_px < 3 || window_px % 2 == 0)
    throw BadOption("window_px", window_px, "must be odd and >= 3");
  if (max_level < 0 || max_level > 8) throw BadOption("max_level", max_level, "must be in [0, 8]");
  if (predicted_max_level < 0 || predicted_max_level > max_level) {
    throw BadOption("predicted_max_level", predicted_max_level, "must be in [0, max_level]");
  }
  if (max_iterations < 1) throw BadOption("max_iterations", max_iterations, "must be >= 1");
  if (!Positive(epsilon_px)) throw BadOption("epsilon_px", epsilon_px, "must be > 0");
  if (!NonNegative(min_eigen_threshold))
    throw BadOption("min_eigen_threshold", min_eigen_threshold, "must be >= 0");
  if (!Positive(forward_backward_max_px))
    throw BadOption("forward_backward_max_px", forward_backward_max_px, "must be > 0");
  if (!(forward_backward_along_edge_factor >= 1.0) ||
      !std::isfinite(forward_backward_along_edge_factor)) {
    throw BadOption("forward_backward_along_edge_factor", forward_backward_along_edge_factor,
                    "must be finite and >= 1");
  }
}

void TrackFilterOptions::Check() const {
  if (!Positive(max_epipolar_distance_px))
    throw BadOption("max_epipolar_distance_px", max_epipolar_distance_px, "must be > 0");
  if (!NonNegative(min_displacement_px))
    throw BadOption("min_displacement_px", min_displacement_px, "must be >= 0");
  if (min_track_length < 2)
    throw BadOption("min_track_length", min_track_length, "must be >= 2 observations");
  if (max_track_length != 0 && max_track_length < min_track_length) {
    throw BadOption("max_track_length", max_track_length, "must be 0 or >= min_track_length");
  }
  if (!NonNegative(min_epipolar_baseline_m))
    throw BadOption("min_epipolar_baseline_m", min_epipolar_baseline_m, "must be >= 0");
  if (!AcuteDeg(min_edge_epipolar_angle_deg)) {
    throw BadOption("min_edge_epipolar_angle_deg", min_edge_epipolar_angle_deg,
                    "must be in [0, 90)");
  }
  if (!NonNegative(min_track_spacing_px))
    throw BadOption("min_track_spacing_px", min_track_spacing_px, "must be >= 0");
  if (!NonNegative(border_px)) throw BadOption("border_px", border_px, "must be >= 0");
}

void EstimationOptions::Check() const {
  if (max_iterations < 1) throw BadOption("max_iterations", max_iterations, "must be >= 1");
  if (!Positive(convergence_step_m))
    throw BadOption("convergence_step_m", convergence_step_m, "must be > 0");
  if (!Positive(max_mean_reprojection_px))
    throw BadOption("max_mean_reprojection_px", max_mean_reprojection_px, "must be > 0");
  if (!Positive(max_range_m)) throw BadOption("max_range_m", max_range_m, "must be > 0");
  if (!(Positive(min_depth_m) && min_depth_m < max_range_m)) {
    throw BadOption("min_depth_m", min_depth_m, "must be in (0, max_range_m)");
  }
  if (!AcuteDeg(min_triangulation_angle_deg)) {
    throw BadOption("min_triangulation_angle_deg", min_triangulation_angle_deg,
                    "must be in [0, 90)");
  }
  if (!Positive(min_baseline_m)) throw BadOption("min_baseline_m", min_baseline_m, "must be > 0");
  if (!Positive(pixel_sigma_px)) throw BadOption("pixel_sigma_px", pixel_sigma_px, "must be > 0");
  if (!(Finite(along_edge_sigma_factor) && along_edge_sigma_factor >= 1.0)) {
    throw BadOption("along_edge_sigma_factor", along_edge_sigma_factor, "must be >= 1");
  }
  if (!(max_position_sigma_m > 0.0))
    throw BadOption("max_position_sigma_m", max_position_sigma_m, "must be > 0 (inf: off)");
}

void FrontendOptions::Check() const {
  if (keyframe_period < 1) throw BadOption("keyframe_period", keyframe_period, "must be >= 1");
  CheckSection("edge_points", edge_points);
  CheckSection("corners", corners);
  CheckSection("klt", klt);
  CheckSection("filters", filters);
  CheckSection("estimation", estimation);
  if (max_active_tracks < 1)
    throw BadOption("max_active_tracks", max_active_tracks, "must be >= 1");
  if (num_threads < 1 || num_threads > 256)
    throw BadOption("num_threads", num_threads, "must be in [1, 256]");
  if (!(Positive(budget_tracking_share) && budget_tracking_share <= 1.0)) {
    throw BadOption("budget_tracking_share", budget_tracking_share, "must be in (0, 1]");
  }
}

}  // namespace edgecarve
