// Point estimation from a track with known camera poses.
//
// Initial value: the two-view optimal (Hartley-Sturm) triangulation of the
// first and last measurement, computed with Lindstrom's closed-form iteration
// ("Triangulation made easy", CVPR 2010), which minimises the same L2 pixel
// cost under the epipolar constraint, followed by the exact linear
// intersection of the corrected pair. Then Gauss-Newton in double over all
// measurements, and the acceptance tests of EstimationOptions.
#pragma once

#include <Eigen/Core>

#include <optional>
#include <vector>

#include "core/common/camera.h"
#include "core/common/pose.h"
#include "core/frontend/frontend_options.h"

namespace edgecarve {

struct PointObservation {
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  Rigid3d camera_from_world = Rigid3d::Identity();
  // Unit normal of the tracked edge in this image (zero: a corner, whose
  // measurement noise is isotropic). Used by the uncertainty test and, with
  // EstimationOptions::weighted_refinement, by Gauss-Newton.
  Eigen::Vector2d edge_normal = Eigen::Vector2d::Zero();
};

enum class EstimateStatus {
  kAccepted,
  kTooFewObservations,  // fewer than two
  kNonFinite,           // NaN/inf in a measurement, a pose or the solution
  kDegenerate,          // no baseline, or the linear system has no finite solution
  kSmallAngle,          // triangulation angle below the minimum
  kBehindCamera,        // closer than min_depth_m to (or behind) an observing camera
  kTooFar,              // beyond max_range_m from every observing camera
  kReprojection,        // mean reprojection error above the bound
  kUncertain,           // predicted position uncertainty above the bound
};

const char* ToString(EstimateStatus status);

struct PointEstimate {
  EstimateStatus status = EstimateStatus::kDegenerate;
  Eigen::Vector3d point_in_world = Eigen::Vector3d::Zero();
  double mean_reprojection_error_px = 0.0;
  double triangulation_angle_deg = 0.0;
  // Standard deviation of the position along its worst direction, from the
  // information matrix of the measurements with options.pixel_sigma_px
  // across edges and options.along_edge_sigma_factor times more along them.
  double position_sigma_m = 0.0;
  int iterations = 0;  // Gauss-Newton iterations run
};

// Corrects a pixel pair to the closest pair (sum of squared pixel distances)
// satisfying p_b^T F p_a = 0. Returns false when the correction is undefined.
bool CorrectToEpipolar(const Eigen::Matrix3d& fundamental, Eigen::Vector2d* pixel_a,
                       Eigen::Vector2d* pixel_b);

// Two-view optimal triangulation (see the file comment); nullopt when the
// rays are parallel or the inputs are degenerate.
std::optional<Eigen::Vector3d> TriangulateTwoView(const PinholeIntrinsics& intrinsics,
                                                  const PointObservation& a,
                                                  const PointObservation& b);

struct GaussNewtonResult {
  Eigen::Vector3d point_in_world = Eigen::Vector3d::Zero();
  double mean_reprojection_error_px = 0.0;
  int iterations = 0;
  bool ok = false;  // false when the normal equations became singular or non-finite
};

// Minimises the sum of squared pixel residuals over all observations, each
// weighted along an edge by 1 / along_edge_factor^2 (1: the plain pixel
// cost). A step that does not lower the cost is halved (up to a few times)
// before stopping.
GaussNewtonResult RefinePoint(const PinholeIntrinsics& intrinsics,
                              const std::vector<PointObservation>& observations,
                              const Eigen::Vector3d& initial_point_in_world, int max_iterations,
                              double convergence_step_m, double along_edge_factor = 1.0);

// Mean over observations of the pixel distance between measurement and
// projection; +infinity when the point is behind any camera.
double MeanReprojectionError(const PinholeIntrinsics& intrinsics,
                             const std::vector<PointObservation>& observations,
                             const Eigen::Vector3d& point_in_world);

// The whole estimation: two-view initial value on the first and last
// observation, Gauss-Newton, acceptance tests.
PointEstimate EstimatePoint(const PinholeIntrinsics& intrinsics,
                            const std::vector<PointObservation>& observations,
                            const EstimationOptions& options);

}  // namespace edgecarve
