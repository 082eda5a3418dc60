// Epipolar geometry from known poses.
//
// With camera b's coordinates x_b = R x_a + t of camera a's (b_from_a), the
// fundamental matrix F = K^-T [t]x R K^-1 satisfies p_b^T F p_a = 0 for the
// homogeneous pixels p_a, p_b of one scene point.
#pragma once

#include <Eigen/Core>

#include "core/common/camera.h"
#include "core/common/pose.h"

namespace edgecarve {

// F such that p_b^T F p_a = 0, from both cameras' world_from_camera poses. It
// is zero when the camera centres coincide (no epipolar geometry).
Eigen::Matrix3d FundamentalFromPoses(const PinholeIntrinsics& intrinsics,
                                     const Rigid3d& world_from_camera_a,
                                     const Rigid3d& world_from_camera_b);

// Distance in pixels of pixel_b to the epipolar line F * pixel_a in image b;
// +infinity when the line is undefined (F * pixel_a has no direction).
double EpipolarDistance(const Eigen::Matrix3d& fundamental, const Eigen::Vector2d& pixel_a,
                        const Eigen::Vector2d& pixel_b);

}  // namespace edgecarve
