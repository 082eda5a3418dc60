#include "core/carving/carver_options.h"

#include <cmath>

#include "core/common/options.h"

namespace edgecarve {

void CarverOptions::Check() const {
  auto finite_nonneg = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (!finite_nonneg(w1) || w1 <= 0.0) throw BadOption("w1", w1, "must be > 0");
  if (!finite_nonneg(w2)) throw BadOption("w2", w2, "must be >= 0");
  if (!finite_nonneg(w3)) throw BadOption("w3", w3, "must be >= 0");
  if (w1 > 1e6) throw BadOption("w1", w1, "must be <= 1e6");
  if (w2 > 1e6) throw BadOption("w2", w2, "must be <= 1e6");
  if (w3 > 1e6) throw BadOption("w3", w3, "must be <= 1e6");
  if (!finite_nonneg(free_vote_threshold) || free_vote_threshold <= 0.0) {
    throw BadOption("free_vote_threshold", free_vote_threshold, "must be > 0");
  }
  if (!finite_nonneg(cone_stop_m) || cone_stop_m > max_ray_length_m) {
    throw BadOption("cone_stop_m", cone_stop_m, "must be in [0, max_ray_length_m]");
  }
  if (!body_box_m.empty() && body_box_m.size() != 6) {
    throw BadOption("body_box_m", body_box_m,
                    "must hold 6 values (x_min x_max y_min y_max z_min z_max) or none");
  }
  for (double v : body_box_m) {
    if (!std::isfinite(v) || std::abs(v) > 20.0)
      throw BadOption("body_box_m", body_box_m, "values must be in [-20, 20] m");
  }
  if (HasBody()) {
    if (body_box_m[0] >= body_box_m[1] || body_box_m[2] >= body_box_m[3] ||
        body_box_m[4] >= body_box_m[5]) {
      throw BadOption("body_box_m", body_box_m,
                      "must be x_min < x_max, y_min < y_max, z_min < z_max (or all 0)");
    }
    if (!std::isfinite(body_refresh_m) || body_refresh_m < 0.0 || body_refresh_m > 1000.0) {
      throw BadOption("body_refresh_m", body_refresh_m, "must be in [0, 1000] m");
    }
  }
  if (bridge_max_cells > 64) throw BadOption("bridge_max_cells", bridge_max_cells, "must be <= 64");
  if (!std::isfinite(steiner_step_m) || steiner_step_m <= 0.0)
    throw BadOption("steiner_step_m", steiner_step_m, "must be > 0");
  if (!std::isfinite(max_ray_length_m) || max_ray_length_m <= 0.0) {
    throw BadOption("max_ray_length_m", max_ray_length_m, "must be > 0");
  }
  if (!std::isfinite(steiner_radius_m) || steiner_radius_m < max_ray_length_m + steiner_step_m) {
    throw BadOption("steiner_radius_m", steiner_radius_m,
                    "must be >= max_ray_length_m + steiner_step_m");
  }
  if (steiner_radius_m / steiner_step_m > 200.0) {
    throw BadOption("steiner_radius_m", steiner_radius_m, "must be <= 200 * steiner_step_m");
  }
  if (shrink_rings < 0) throw BadOption("shrink_rings", shrink_rings, "must be >= 0");
  if (max_shrink_rings < shrink_rings || max_shrink_rings > 16) {
    throw BadOption("max_shrink_rings", max_shrink_rings, "must be in [shrink_rings, 16]");
  }
  if (retirement_enabled) {
    if (!std::isfinite(retire_distance_m) ||
        retire_distance_m <= steiner_radius_m + steiner_step_m) {
      throw BadOption("retire_distance_m", retire_distance_m,
                      "must be > steiner_radius_m + steiner_step_m");
    }
    if (!std::isfinite(retire_bucket_m) || retire_bucket_m <= 0.0) {
      throw BadOption("retire_bucket_m", retire_bucket_m, "must be > 0");
    }
    if (retire_removal_spread < 1 || retire_removal_spread > 1000) {
      throw BadOption("retire_removal_spread", retire_removal_spread, "must be in [1, 1000]");
    }
  }
  if (moving_min_rays == 0) throw BadOption("moving_min_rays", moving_min_rays, "must be >= 1");
  if (moving_min_cameras == 0 || moving_min_cameras > moving_min_rays) {
    throw BadOption("moving_min_cameras", moving_min_cameras, "must be in [1, moving_min_rays]");
  }
  if (!finite_nonneg(moving_min_beyond_m) || moving_min_beyond_m > max_ray_length_m) {
    throw BadOption("moving_min_beyond_m", moving_min_beyond_m,
                    "must be in [0, max_ray_length_m]");
  }
  if (!finite_nonneg(moving_beyond_ratio) || moving_beyond_ratio > 1.0) {
    throw BadOption("moving_beyond_ratio", moving_beyond_ratio, "must be in [0, 1]");
  }
  if (!std::isfinite(moving_pass_angle_deg) || moving_pass_angle_deg <= 0.0 ||
      moving_pass_angle_deg >= 45.0) {
    throw BadOption("moving_pass_angle_deg", moving_pass_angle_deg, "must be in (0, 45)");
  }
  if (!std::isfinite(moving_max_gap_deg) || moving_max_gap_deg <= 0.0 ||
      moving_max_gap_deg >= 180.0) {
    throw BadOption("moving_max_gap_deg", moving_max_gap_deg, "must be in (0, 180)");
  }
  if (max_points == 0) throw BadOption("max_points", max_points, "must be > 0");
  if (max_cells == 0) throw BadOption("max_cells", max_cells, "must be > 0");
  if (!std::isfinite(artifact_angle_deg) || artifact_angle_deg <= 0.0 ||
      artifact_angle_deg >= 180.0) {
    throw BadOption("artifact_angle_deg", artifact_angle_deg, "must be in (0, 180)");
  }
}

}  // namespace edgecarve
