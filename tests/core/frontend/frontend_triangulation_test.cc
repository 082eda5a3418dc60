#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "core/common/camera.h"
#include "core/common/pose.h"
#include "core/frontend/epipolar.h"
#include "core/frontend/triangulation.h"

namespace edgecarve {
namespace {

PinholeIntrinsics KittiLikeCamera() {
  PinholeIntrinsics k;
  k.fx = 720.0;
  k.fy = 720.0;
  k.cx = 620.0;
  k.cy = 190.0;
  k.width = 1242;
  k.height = 375;
  return k;
}

// A car driving forward (camera z) 1 m per frame with a slight drift to the
// right and a small yaw, as on a KITTI drive.
std::vector<Rigid3d> DrivingPoses(int count) {
  std::vector<Rigid3d> poses;
  for (int i = 0; i < count; ++i) {
    Rigid3d world_from_camera = Rigid3d::Identity();
    world_from_camera.linear() = RotationFromRollPitchYaw(0.0, 0.01 * i, 0.0);
    world_from_camera.translation() = Eigen::Vector3d(0.05 * i, 0.0, 1.0 * i);
    poses.push_back(world_from_camera);
  }
  return poses;
}

std::vector<PointObservation> Observe(const PinholeIntrinsics& k, const std::vector<Rigid3d>& poses,
                                      const Eigen::Vector3d& point, double noise_px,
                                      std::mt19937* rng) {
  std::normal_distribution<double> noise(0.0, noise_px);
  std::vector<PointObservation> observations;
  for (const Rigid3d& world_from_camera : poses) {
    PointObservation o;
    o.camera_from_world = world_from_camera.inverse();
    const auto pixel = k.Project(o.camera_from_world * point);
    if (!pixel) continue;
    o.pixel = *pixel;
    if (noise_px > 0.0) o.pixel += Eigen::Vector2d(noise(*rng), noise(*rng));
    observations.push_back(o);
  }
  return observations;
}

TEST(TriangulationTest, CorrectionSatisfiesTheConstraintAndIsNoWorseThanTruth) {
  const PinholeIntrinsics k = KittiLikeCamera();
  const auto poses = DrivingPoses(6);
  const Eigen::Matrix3d f = FundamentalFromPoses(k, poses.front(), poses.back());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> lateral(-8.0, 8.0);
  std::uniform_real_distribution<double> depth(8.0, 30.0);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d point(lateral(rng), 0.2 * lateral(rng), depth(rng));
    const auto a = k.Project(poses.front().inverse() * point);
    const auto b = k.Project(poses.back().inverse() * point);
    ASSERT_TRUE(a && b);
    Eigen::Vector2d pa = *a + Eigen::Vector2d(noise(rng), noise(rng));
    Eigen::Vector2d pb = *b + Eigen::Vector2d(noise(rng), noise(rng));
    const Eigen::Vector2d measured_a = pa;
    const Eigen::Vector2d measured_b = pb;
    ASSERT_TRUE(CorrectToEpipolar(f, &pa, &pb));
    EXPECT_LT(EpipolarDistance(f, pa, pb), 1e-6);
    const double cost = (pa - measured_a).squaredNorm() + (pb - measured_b).squaredNorm();
    const double truth_cost = (*a - measured_a).squaredNorm() + (*b - measured_b).squaredNorm();
    EXPECT_LE(cost, truth_cost + 1e-9);
  }
}

TEST(TriangulationTest, ExactObservationsAreRecoveredExactly) {
  const PinholeIntrinsics k = KittiLikeCamera();
  const auto poses = DrivingPoses(8);
  EstimationOptions options;
  options.max_position_sigma_m = std::numeric_limits<double>::infinity();
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> lateral(-10.0, 10.0);
  std::uniform_real_distribution<double> depth(10.0, 35.0);
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Vector3d point(lateral(rng), 0.15 * lateral(rng), depth(rng));
    const auto observations = Observe(k, poses, point, 0.0, &rng);
    ASSERT_GE(observations.size(), 2U);
    const auto two_view = TriangulateTwoView(k, observations.front(), observations.back());
    ASSERT_TRUE(two_view);
    EXPECT_LT((*two_view - point).norm(), 1e-6);
    const PointEstimate e = EstimatePoint(k, observations, options);
    if (e.status == EstimateStatus::kSmallAngle) continue;  // near the focus of expansion
    ASSERT_EQ(e.status, EstimateStatus::kAccepted) << ToString(e.status);
    EXPECT_LT((e.point_in_world - point).norm(), 1e-7);
    EXPECT_LT(e.mean_reprojection_error_px, 1e-6);
  }
}

TEST(TriangulationTest, NoisyObservationsStayWithinTheExpectedErrorBound) {
  const PinholeIntrinsics k = KittiLikeCamera();
  const auto poses = DrivingPoses(8);
  constexpr double kNoisePx = 0.5;
  EstimationOptions options;
  options.min_triangulation_angle_deg = 0.0;
  options.pixel_sigma_px = kNoisePx;
  options.max_position_sigma_m = std::numeric_limits<double>::infinity();
  int within_predicted = 0;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> lateral(4.0, 10.0);
  std::uniform_real_distribution<double> side(-1.0, 1.0);
  std::uniform_real_distribution<double> depth(12.0, 20.0);
  std::vector<double> gn_errors;
  std::vector<double> two_view_errors;
  std::vector<double> reprojection;
  for (int trial = 0; trial < 300; ++trial) {
    const double x = std::copysign(lateral(rng), side(rng));
    const Eigen::Vector3d point(x, 0.1 * lateral(rng), depth(rng));
    const auto observations = Observe(k, poses, point, kNoisePx, &rng);
    const PointEstimate e = EstimatePoint(k, observations, options);
    ASSERT_EQ(e.status, EstimateStatus::kAccepted) << ToString(e.status);
    const auto two_view = TriangulateTwoView(k, observations.front(), observations.back());
    ASSERT_TRUE(two_view);
    gn_errors.push_back((e.point_in_world - point).norm());
    // The first-order sigma along the worst axis bounds the error well.
    if (gn_errors.back() <= 4.0 * e.position_sigma_m) ++within_predicted;
    two_view_errors.push_back((*two_view - point).norm());
    reprojection.push_back(e.mean_reprojection_error_px);
  }
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  // Lateral points 4-10 m off the path at 12-20 m, 7 m of driving: first-order
  // depth error sigma * z^2 / (f * b_lateral) is a few centimetres.
  EXPECT_LT(median(gn_errors), 0.05);
  EXPECT_LT(*std::max_element(gn_errors.begin(), gn_errors.end()), 0.5);
  // Using every measurement beats the two-view initial value.
  EXPECT_LT(median(gn_errors), median(two_view_errors));
  EXPECT_GE(within_predicted, 295);
  // The residual of a correct fit is about the noise (mean norm of a 2D
  // Gaussian of sigma 0.5 is 0.63 px, less the 3 fitted dof).
  EXPECT_GT(median(reprojection), 0.3);
  EXPECT_LT(median(reprojection), 0.8);
}

TEST(TriangulationTest, GaussNewtonConvergesFromAPerturbedStart) {
  const PinholeIntrinsics k = KittiLikeCamera();
  const auto poses = DrivingPoses(8);
  std::mt19937 rng(5);
  const Eigen::Vector3d point(6.0, 1.0, 18.0);
  const auto observations = Observe(k, poses, point, 0.0, &rng);
  const GaussNewtonResult r =
      RefinePoint(k, observations, point + Eigen::Vector3d(0.5, -0.3, 2.0), 50, 1e-9);
  ASSERT_TRUE(r.ok);
  EXPECT_LT((r.point_in_world - point).norm(), 1e-6);
  EXPECT_LT(r.iterations, 50);
}

TEST(TriangulationTest, ZeroBaselineIsDegenerate) {
  const PinholeIntrinsics k = KittiLikeCamera();
  std::vector<Rigid3d> poses(5, Rigid3d::Identity());
  for (int i = 0; i < 5; ++i) poses[i].linear() = RotationFromRollPitchYaw(0.0, 0.02 * i, 0.0);
  std::mt19937 rng(2);
  const auto observations = Observe(k, poses, Eigen::Vector3d(2.0, 0.5, 15.0), 0.0, &rng);
  ASSERT_EQ(observations.size(), 5U);
  EXPECT_EQ(EstimatePoint(k, observations, EstimationOptions()).status,
            EstimateStatus::kDegenerate);
}

TEST(TriangulationTest, PointBehindTheCamerasIsRejected) {
  const PinholeIntrinsics k = KittiLikeCamera();
  std::vector<PointObservation> observations;
  const Eigen::Vector3d behind(1.0, 0.3, -12.0);
  for (int i = 0; i < 5; ++i) {
    PointObservation o;
    Rigid3d world_from_camera = Rigid3d::Identity();
    world_from_camera.translation() = Eigen::Vector3d(0.5 * i, 0.0, 0.0);
    o.camera_from_world = world_from_camera.inverse();
    // The pinhole formula without the z > 0 test: the pixel a point behind
    // the camera would leave if it were imaged through the centre.
    const Eigen::Vector3d pc = o.camera_from_world * behind;
    o.pixel = Eigen::Vector2d(k.fx * pc.x() / pc.z() + k.cx, k.fy * pc.y() / pc.z() + k.cy);
    observations.push_back(o);
  }
  const PointEstimate e = EstimatePoint(k, observations, EstimationOptions());
  EXPECT_EQ(e.status, EstimateStatus::kBehindCamera) << ToString(e.status);
}

TEST(TriangulationTest, NonFiniteInputIsRejected) {
  const PinholeIntrinsics k = KittiLikeCamera();
  const auto poses = DrivingPoses(5);
  std::mt19937 rng(4);
  auto observations = Observe(k, poses, Eigen::Vector3d(5.0, 0.5, 15.0), 0.0, &rng);
  auto with_nan_pixel = observations;
  with_nan_pixel[2].pixel.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(EstimatePoint(k, with_nan_pixel, EstimationOptions()).status,
            EstimateStatus::kNonFinite);
  auto with_nan_pose = observations;
  with_nan_pose[1].camera_from_world.translation().z() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(EstimatePoint(k, with_nan_pose, EstimationOptions()).status,
            EstimateStatus::kNonFinite);
  EXPECT_EQ(EstimatePoint(k, {observations.front()}, EstimationOptions()).status,
            EstimateStatus::kTooFewObservations);
}

TEST(TriangulationTest, RangeAngleAndReprojectionLimits) {
  const PinholeIntrinsics k = KittiLikeCamera();
  std::mt19937 rng(6);
  // 60 m away, 7 m of driving: far beyond the 40 m default.
  const auto far = Observe(k, DrivingPoses(8), Eigen::Vector3d(15.0, 1.0, 67.0), 0.0, &rng);
  EXPECT_EQ(EstimatePoint(k, far, EstimationOptions()).status, EstimateStatus::kTooFar);
  // 30 m away with 10 cm of sideways motion: 0.2 degrees.
  std::vector<Rigid3d> short_baseline(3, Rigid3d::Identity());
  for (int i = 0; i < 3; ++i) short_baseline[i].translation().x() = 0.05 * i;
  const auto narrow = Observe(k, short_baseline, Eigen::Vector3d(1.0, 0.5, 30.0), 0.0, &rng);
  EXPECT_EQ(EstimatePoint(k, narrow, EstimationOptions()).status, EstimateStatus::kSmallAngle);
  // 30 m ahead, 8 m to the side, 5 m of driving (2.3 degrees): uncertain depth.
  const auto uncertain = Observe(k, DrivingPoses(6), Eigen::Vector3d(8.0, 1.0, 30.0), 0.0, &rng);
  EstimationOptions strict;
  strict.max_position_sigma_m = 0.1;
  const PointEstimate u = EstimatePoint(k, uncertain, strict);
  EXPECT_EQ(u.status, EstimateStatus::kUncertain) << ToString(u.status);
  EXPECT_GT(u.position_sigma_m, 0.1);
  strict.max_position_sigma_m = 10.0;
  EXPECT_EQ(EstimatePoint(k, uncertain, strict).status, EstimateStatus::kAccepted);
  // One measurement 30 px off: the mean error exceeds 2 px.
  auto outlier = Observe(k, DrivingPoses(8), Eigen::Vector3d(6.0, 1.0, 18.0), 0.0, &rng);
  outlier[4].pixel += Eigen::Vector2d(0.0, 30.0);
  const PointEstimate e = EstimatePoint(k, outlier, EstimationOptions());
  EXPECT_EQ(e.status, EstimateStatus::kReprojection) << ToString(e.status);
  EXPECT_GT(e.mean_reprojection_error_px, 2.0);
}

TEST(TriangulationTest, AlongEdgeNoiseInflatesTheSigmaOfEdgesAlongTheEpipolarLine) {
  // The aperture model: a measurement on an edge is along_edge_sigma_factor
  // times less certain along the edge. An edge running along the epipolar
  // line (the pixel's flow direction) then holds the depth that much less;
  // an edge across it keeps the depth; a corner (no normal) is isotropic.
  const PinholeIntrinsics k = KittiLikeCamera();
  std::mt19937 rng(8);
  const auto exact = Observe(k, DrivingPoses(8), Eigen::Vector3d(6.0, 1.0, 18.0), 0.0, &rng);
  const Eigen::Vector2d flow = (exact.back().pixel - exact.front().pixel).normalized();
  auto with_normal = [&](const Eigen::Vector2d& normal) {
    auto observations = exact;
    for (auto& o : observations) o.edge_normal = normal;
    return observations;
  };
  EstimationOptions options;
  options.max_position_sigma_m = std::numeric_limits<double>::infinity();
  options.along_edge_sigma_factor = 3.0;
  const PointEstimate corner = EstimatePoint(k, exact, options);
  const PointEstimate along =
      EstimatePoint(k, with_normal(Eigen::Vector2d(-flow.y(), flow.x())), options);
  const PointEstimate across = EstimatePoint(k, with_normal(flow), options);
  ASSERT_EQ(corner.status, EstimateStatus::kAccepted) << ToString(corner.status);
  ASSERT_EQ(along.status, EstimateStatus::kAccepted) << ToString(along.status);
  ASSERT_EQ(across.status, EstimateStatus::kAccepted) << ToString(across.status);
  // The model changes the uncertainty only, never the estimate.
  EXPECT_EQ(along.point_in_world, corner.point_in_world);
  EXPECT_GT(along.position_sigma_m, 2.5 * corner.position_sigma_m);
  EXPECT_LE(along.position_sigma_m, 3.0 * corner.position_sigma_m * (1.0 + 1e-9));
  EXPECT_LT(across.position_sigma_m, 1.2 * corner.position_sigma_m);
  EXPECT_GE(across.position_sigma_m, corner.position_sigma_m * (1.0 - 1e-9));
  // Factor 1: isotropic whatever the normal.
  options.along_edge_sigma_factor = 1.0;
  EXPECT_NEAR(
      EstimatePoint(k, with_normal(Eigen::Vector2d(-flow.y(), flow.x())), options).position_sigma_m,
      corner.position_sigma_m, 1e-12);
}

TEST(TriangulationTest, WeightedRefinementKeepsASlidingEdgePointOnItsEdge) {
  // KLT on an edge slides along it: each measurement of a point on a 3D edge
  // is off along the image edge. The plain pixel cost turns the slides into
  // a position error in any direction; with the aperture weights the
  // estimate moves along the 3D edge (still on the surface) instead.
  const PinholeIntrinsics k = KittiLikeCamera();
  const auto poses = DrivingPoses(6);
  const Eigen::Vector3d edge_point(4.0, 1.2, 15.0);
  const Eigen::Vector3d edge_direction = Eigen::Vector3d(0.0, 1.0, 0.3).normalized();
  auto distance_to_edge = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d d = p - edge_point;
    return (d - d.dot(edge_direction) * edge_direction).norm();
  };
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> slide(-2.0, 2.0);  // pixels along the image edge
  double plain_sum = 0.0, weighted_sum = 0.0;
  constexpr int kTrials = 50;
  for (int trial = 0; trial < kTrials; ++trial) {
    auto observations = Observe(k, poses, edge_point, 0.0, &rng);
    ASSERT_EQ(observations.size(), poses.size());
    for (auto& o : observations) {
      const Eigen::Vector3d a = o.camera_from_world * edge_point;
      const Eigen::Vector3d b = o.camera_from_world * (edge_point + edge_direction);
      const Eigen::Vector2d tangent = (*k.Project(b) - *k.Project(a)).normalized();
      o.edge_normal = Eigen::Vector2d(-tangent.y(), tangent.x());
      o.pixel += slide(rng) * tangent;
    }
    const Eigen::Vector3d start = edge_point + Eigen::Vector3d(0.2, -0.1, 0.5);
    const GaussNewtonResult plain = RefinePoint(k, observations, start, 50, 1e-9, 1.0);
    const GaussNewtonResult weighted = RefinePoint(k, observations, start, 50, 1e-9, 3.0);
    ASSERT_TRUE(plain.ok);
    ASSERT_TRUE(weighted.ok);
    plain_sum += distance_to_edge(plain.point_in_world);
    weighted_sum += distance_to_edge(weighted.point_in_world);
  }
  EXPECT_LT(weighted_sum, 0.5 * plain_sum);
  // Exact measurements are fitted exactly either way.
  const auto exact = Observe(k, poses, edge_point, 0.0, &rng);
  EXPECT_LT((RefinePoint(k, exact, edge_point + Eigen::Vector3d(0.3, 0.1, 1.0), 50, 1e-12, 3.0)
                 .point_in_world -
             edge_point)
                .norm(),
            1e-6);
}

}  // namespace
}  // namespace edgecarve
