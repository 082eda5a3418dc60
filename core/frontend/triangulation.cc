#include "core/frontend/triangulation.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/frontend/epipolar.h"

namespace edgecarve {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;
// A step that raises the cost is halved at most this often before GN stops:
// beyond that the minimum is reached to numerical precision.
constexpr int kMaxStepHalvings = 8;

bool AllFinite(const PointObservation& o) {
  return o.pixel.allFinite() && o.camera_from_world.matrix().allFinite();
}

// Measurement weight in pixel units: I for corners (and for factor 1); for an
// edge with unit normal n and tangent t, n n^T + t t^T / factor^2 (the
// measurement is `factor` times less certain along the edge).
Eigen::Matrix2d MeasurementWeight(const PointObservation& o, double along_edge_factor) {
  const double norm = o.edge_normal.norm();
  if (!(norm > 0.0) || !(along_edge_factor > 1.0)) return Eigen::Matrix2d::Identity();
  const Eigen::Vector2d n = o.edge_normal / norm;
  const Eigen::Vector2d t(-n.y(), n.x());
  return n * n.transpose() + t * t.transpose() / (along_edge_factor * along_edge_factor);
}

double SquaredCost(const PinholeIntrinsics& k, const std::vector<PointObservation>& observations,
                   const Eigen::Vector3d& point, double along_edge_factor) {
  double sum = 0.0;
  for (const auto& o : observations) {
    const Eigen::Vector3d pc = o.camera_from_world * point;
    if (!(pc.z() > 0.0)) return kInf;
    const Eigen::Vector2d residual(k.fx * pc.x() / pc.z() + k.cx - o.pixel.x(),
                                   k.fy * pc.y() / pc.z() + k.cy - o.pixel.y());
    sum += residual.dot(MeasurementWeight(o, along_edge_factor) * residual);
  }
  return sum;
}

// Information matrix of the position, sum of J^T W J over the observations
// (W: MeasurementWeight), in units of 1 / pixel_sigma^2. Cameras the point is
// behind contribute nothing.
Eigen::Matrix3d InformationMatrix(const PinholeIntrinsics& k,
                                  const std::vector<PointObservation>& observations,
                                  const Eigen::Vector3d& point, double along_edge_factor) {
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (const auto& o : observations) {
    const Eigen::Vector3d pc = o.camera_from_world * point;
    if (!(pc.z() > 0.0)) continue;
    const double inv_z = 1.0 / pc.z();
    Eigen::Matrix<double, 2, 3> d_proj;
    d_proj << k.fx * inv_z, 0.0, -k.fx * pc.x() * inv_z * inv_z, 0.0, k.fy * inv_z,
        -k.fy * pc.y() * inv_z * inv_z;
    const Eigen::Matrix<double, 2, 3> jacobian = d_proj * o.camera_from_world.linear();
    h.noalias() += jacobian.transpose() * MeasurementWeight(o, along_edge_factor) * jacobian;
  }
  return h;
}

double AngleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// Largest angle at the point between the rays of the first or last camera and
// any other: O(n) and, for a monotone drive, the largest pairwise angle.
double TriangulationAngleDeg(const std::vector<PointObservation>& observations,
                             const Eigen::Vector3d& point) {
  auto ray = [&](const PointObservation& o) {
    return Eigen::Vector3d(point - o.camera_from_world.inverse().translation());
  };
  const Eigen::Vector3d first = ray(observations.front());
  const Eigen::Vector3d last = ray(observations.back());
  double best = 0.0;
  for (const auto& o : observations) {
    const Eigen::Vector3d r = ray(o);
    best = std::max({best, AngleBetween(first, r), AngleBetween(last, r)});
  }
  return best * kRadToDeg;
}

}  // namespace

const char* ToString(EstimateStatus status) {
  switch (status) {
    case EstimateStatus::kAccepted:
      return "accepted";
    case EstimateStatus::kTooFewObservations:
      return "too_few_observations";
    case EstimateStatus::kNonFinite:
      return "non_finite";
    case EstimateStatus::kDegenerate:
      return "degenerate";
    case EstimateStatus::kSmallAngle:
      return "small_angle";
    case EstimateStatus::kBehindCamera:
      return "behind_camera";
    case EstimateStatus::kTooFar:
      return "too_far";
    case EstimateStatus::kReprojection:
      return "reprojection";
    case EstimateStatus::kUncertain:
      return "uncertain";
  }
  return "unknown";
}

bool CorrectToEpipolar(const Eigen::Matrix3d& fundamental, Eigen::Vector2d* pixel_a,
                       Eigen::Vector2d* pixel_b) {
  // Lindstrom's niter2 with x = p_b, x' = p_a and constraint x^T F x' = 0.
  const Eigen::Vector3d x = pixel_b->homogeneous();
  const Eigen::Vector3d xp = pixel_a->homogeneous();
  const Eigen::Matrix2d f2 = fundamental.topLeftCorner<2, 2>();
  Eigen::Vector2d n = (fundamental * xp).head<2>();
  Eigen::Vector2d np = (fundamental.transpose() * x).head<2>();
  const double a = n.dot(f2 * np);
  const double b = 0.5 * (n.squaredNorm() + np.squaredNorm());
  const double c = x.dot(fundamental * xp);
  const double disc = b * b - a * c;
  if (!(disc >= 0.0) || !(b > 0.0)) return false;
  const double d = std::sqrt(disc);
  double lambda = c / (b + d);
  Eigen::Vector2d dx = lambda * n;
  Eigen::Vector2d dxp = lambda * np;
  n -= f2 * dxp;
  np -= f2.transpose() * dx;
  const double denom = n.squaredNorm() + np.squaredNorm();
  if (!(denom > 0.0)) return false;
  lambda *= 2.0 * d / denom;
  dx = lambda * n;
  dxp = lambda * np;
  *pixel_b -= dx;
  *pixel_a -= dxp;
  return pixel_a->allFinite() && pixel_b->allFinite();
}

std::optional<Eigen::Vector3d> TriangulateTwoView(const PinholeIntrinsics& intrinsics,
                                                  const PointObservation& a,
                                                  const PointObservation& b) {
  if (!AllFinite(a) || !AllFinite(b)) return std::nullopt;
  const Eigen::Matrix3d fundamental = FundamentalFromPoses(
      intrinsics, a.camera_from_world.inverse(), b.camera_from_world.inverse());
  Eigen::Vector2d pa = a.pixel;
  Eigen::Vector2d pb = b.pixel;
  if (!CorrectToEpipolar(fundamental, &pa, &pb)) return std::nullopt;
  // Linear intersection in normalised coordinates (the corrected rays meet,
  // so this is exact up to rounding).
  Eigen::Matrix4d system;
  const PointObservation* views[2] = {&a, &b};
  const Eigen::Vector2d pixels[2] = {pa, pb};
  for (int i = 0; i < 2; ++i) {
    const Eigen::Vector3d ray = intrinsics.Unproject(pixels[i]);
    const Eigen::Matrix<double, 3, 4> p = views[i]->camera_from_world.matrix().topRows<3>();
    system.row(2 * i) = ray.x() * p.row(2) - p.row(0);
    system.row(2 * i + 1) = ray.y() * p.row(2) - p.row(1);
  }
  const Eigen::JacobiSVD<Eigen::Matrix4d> svd(system, Eigen::ComputeFullV);
  const Eigen::Vector4d solution = svd.matrixV().col(3);
  if (!(std::abs(solution.w()) > 1e-12 * solution.head<3>().norm())) return std::nullopt;
  const Eigen::Vector3d point = solution.head<3>() / solution.w();
  if (!point.allFinite()) return std::nullopt;
  return point;
}

double MeanReprojectionError(const PinholeIntrinsics& intrinsics,
                             const std::vector<PointObservation>& observations,
                             const Eigen::Vector3d& point_in_world) {
  if (observations.empty()) return kInf;
  double sum = 0.0;
  for (const auto& o : observations) {
    const auto projected = intrinsics.Project(o.camera_from_world * point_in_world);
    if (!projected) return kInf;
    sum += (*projected - o.pixel).norm();
  }
  return sum / static_cast<double>(observations.size());
}

GaussNewtonResult RefinePoint(const PinholeIntrinsics& intrinsics,
                              const std::vector<PointObservation>& observations,
                              const Eigen::Vector3d& initial_point_in_world, int max_iterations,
                              double convergence_step_m, double along_edge_factor) {
  GaussNewtonResult result;
  Eigen::Vector3d point = initial_point_in_world;
  double cost = SquaredCost(intrinsics, observations, point, along_edge_factor);
  if (!std::isfinite(cost)) return result;
  for (int iteration = 0; iteration < max_iterations; ++iteration) {
    Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    for (const auto& o : observations) {
      const Eigen::Vector3d pc = o.camera_from_world * point;
      const double inv_z = 1.0 / pc.z();
      const Eigen::Vector2d residual(intrinsics.fx * pc.x() * inv_z + intrinsics.cx - o.pixel.x(),
                                     intrinsics.fy * pc.y() * inv_z + intrinsics.cy - o.pixel.y());
      Eigen::Matrix<double, 2, 3> d_proj;
      d_proj << intrinsics.fx * inv_z, 0.0, -intrinsics.fx * pc.x() * inv_z * inv_z, 0.0,
          intrinsics.fy * inv_z, -intrinsics.fy * pc.y() * inv_z * inv_z;
      const Eigen::Matrix<double, 2, 3> jacobian = d_proj * o.camera_from_world.linear();
      const Eigen::Matrix<double, 3, 2> jacobian_t_weight =
          jacobian.transpose() * MeasurementWeight(o, along_edge_factor);
      h.noalias() += jacobian_t_weight * jacobian;
      g.noalias() += jacobian_t_weight * residual;
    }
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(h);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0.0)) return result;
    Eigen::Vector3d step = -ldlt.solve(g);
    if (!step.allFinite()) return result;
    result.iterations = iteration + 1;
    bool improved = false;
    for (int halving = 0; halving <= kMaxStepHalvings; ++halving) {
      const Eigen::Vector3d candidate = point + step;
      const double candidate_cost =
          SquaredCost(intrinsics, observations, candidate, along_edge_factor);
      if (candidate_cost <= cost) {
        point = candidate;
        cost = candidate_cost;
        improved = true;
        break;
      }
      step *= 0.5;
    }
    if (!improved || step.norm() < convergence_step_m) break;
  }
  result.point_in_world = point;
  result.mean_reprojection_error_px = MeanReprojectionError(intrinsics, observations, point);
  result.ok = point.allFinite() && std::isfinite(result.mean_reprojection_error_px);
  return result;
}

PointEstimate EstimatePoint(const PinholeIntrinsics& intrinsics,
                            const std::vector<PointObservation>& observations,
                            const EstimationOptions& options) {
  PointEstimate estimate;
  if (observations.size() < 2) {
    estimate.status = EstimateStatus::kTooFewObservations;
    return estimate;
  }
  if (!std::all_of(observations.begin(), observations.end(), AllFinite)) {
    estimate.status = EstimateStatus::kNonFinite;
    return estimate;
  }
  const Eigen::Vector3d first_centre =
      observations.front().camera_from_world.inverse().translation();
  double baseline = 0.0;
  for (const auto& o : observations) {
    baseline =
        std::max(baseline, (o.camera_from_world.inverse().translation() - first_centre).norm());
  }
  if (baseline < options.min_baseline_m) {
    estimate.status = EstimateStatus::kDegenerate;
    return estimate;
  }
  const auto initial = TriangulateTwoView(intrinsics, observations.front(), observations.back());
  if (!initial) {
    estimate.status = EstimateStatus::kDegenerate;
    return estimate;
  }
  // A two-view solution behind either camera cannot be repaired by GN (it
  // would have to cross the camera plane, where the cost is infinite).
  for (const PointObservation* o : {&observations.front(), &observations.back()}) {
    if (!((o->camera_from_world * *initial).z() >= options.min_depth_m)) {
      estimate.point_in_world = *initial;
      estimate.status = EstimateStatus::kBehindCamera;
      return estimate;
    }
  }
  const GaussNewtonResult refined = RefinePoint(
      intrinsics, observations, *initial, options.max_iterations, options.convergence_step_m,
      options.weighted_refinement ? options.along_edge_sigma_factor : 1.0);
  estimate.iterations = refined.iterations;
  estimate.point_in_world = refined.ok ? refined.point_in_world : *initial;
  if (!refined.ok) {
    estimate.status = refined.point_in_world.allFinite() ? EstimateStatus::kDegenerate
                                                         : EstimateStatus::kNonFinite;
    // The GN failure may come from a point behind a middle camera.
    if (!std::isfinite(MeanReprojectionError(intrinsics, observations, *initial))) {
      estimate.status = EstimateStatus::kBehindCamera;
    }
    return estimate;
  }
  estimate.mean_reprojection_error_px = refined.mean_reprojection_error_px;
  estimate.triangulation_angle_deg = TriangulationAngleDeg(observations, estimate.point_in_world);
  double nearest = kInf;
  for (const auto& o : observations) {
    const Eigen::Vector3d pc = o.camera_from_world * estimate.point_in_world;
    if (!(pc.z() >= options.min_depth_m)) {
      estimate.status = EstimateStatus::kBehindCamera;
      return estimate;
    }
    nearest = std::min(nearest, pc.norm());
  }
  // Standard deviation along the worst direction for the assumed pixel noise:
  // sigma / sqrt(smallest eigenvalue of the information matrix).
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(
      InformationMatrix(intrinsics, observations, estimate.point_in_world,
                        options.along_edge_sigma_factor),
      Eigen::EigenvaluesOnly);
  const double min_eigenvalue = eigen.eigenvalues()(0);
  estimate.position_sigma_m = min_eigenvalue > 0.0
                                  ? options.pixel_sigma_px / std::sqrt(min_eigenvalue)
                                  : std::numeric_limits<double>::infinity();
  if (nearest > options.max_range_m) {
    estimate.status = EstimateStatus::kTooFar;
  } else if (estimate.triangulation_angle_deg < options.min_triangulation_angle_deg) {
    estimate.status = EstimateStatus::kSmallAngle;
  } else if (estimate.mean_reprojection_error_px > options.max_mean_reprojection_px) {
    estimate.status = EstimateStatus::kReprojection;
  } else if (!(estimate.position_sigma_m <= options.max_position_sigma_m)) {
    estimate.status = EstimateStatus::kUncertain;
  } else {
    estimate.status = EstimateStatus::kAccepted;
  }
  return estimate;
}

}  // namespace edgecarve
