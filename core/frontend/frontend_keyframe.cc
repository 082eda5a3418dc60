// Keyframe stages of EdgePointFrontend: new tracks and point estimation.
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <set>

#include "core/common/parallel.h"
#include "core/frontend/detectors.h"
#include "core/frontend/frontend_impl.h"
#include "core/frontend/triangulation.h"

namespace edgecarve {
namespace {

constexpr double kPi = 3.14159265358979323846;

}  // namespace

void EdgePointFrontend::Impl::ExtractNew(const Frame& frame, DurationNs budget_ns,
                                         TimestampNs call_start_ns, FrontendResult* result) {
  FrontendStats& stats = result->stats;
  if (budget_ns > 0 && MonotonicNowNs() - call_start_ns >= budget_ns) {
    stats.extraction_skipped_budget = 1;
    return;
  }
  std::vector<Eigen::Vector2f> gradients;
  const std::vector<Eigen::Vector2f> candidates = DetectCandidates(
      frame.image, options.detector, options.edge_points, options.corners, &gradients);
  stats.extracted = static_cast<int>(candidates.size());

  // Epipole of the previous camera centre in this image: the next motion is
  // assumed to continue the last one, so epipolar lines pass through it.
  std::optional<Eigen::Vector3d> epipole;
  const double min_sin = std::sin(options.filters.min_edge_epipolar_angle_deg * kPi / 180.0);
  if (previous_camera && !gradients.empty() && min_sin > 0.0) {
    const Rigid3d& camera_from_world = cameras.at(frame.sequence).camera_from_world;
    const Eigen::Vector3d previous_centre = previous_world_from_camera.translation();
    if ((camera_from_world.inverse().translation() - previous_centre).norm() >=
        options.filters.min_epipolar_baseline_m) {
      epipole = intrinsics.K() * (camera_from_world * previous_centre);
    }
  }

  // Spacing: a disc around every active track marks forbidden pixels.
  cv::Mat occupied = cv::Mat::zeros(intrinsics.height, intrinsics.width, CV_8UC1);
  const double radius = options.filters.min_track_spacing_px;
  if (radius > 0.0 && !active.empty()) {
    const int r = static_cast<int>(std::ceil(radius));
    for (const Track& track : active) {
      const Eigen::Vector2f& p = track.observations.back().pixel;
      cv::circle(
          occupied,
          cv::Point(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y()))), r,
          cv::Scalar(255), cv::FILLED, cv::LINE_8);
    }
  }
  const double border = options.filters.border_px;
  std::vector<std::size_t> free;  // indices into candidates
  free.reserve(candidates.size());
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    const Eigen::Vector2f& c = candidates[i];
    const int x = static_cast<int>(std::lround(c.x()));
    const int y = static_cast<int>(std::lround(c.y()));
    if (c.x() < border || c.y() < border || c.x() > intrinsics.width - 1.0 - border ||
        c.y() > intrinsics.height - 1.0 - border || occupied.at<std::uint8_t>(y, x) != 0) {
      ++stats.rejected_near_track;
      continue;
    }
    if (epipole) {
      const Eigen::Vector3d line = epipole->cross(Eigen::Vector3d(c.x(), c.y(), 1.0));
      const Eigen::Vector2d direction(line.y(), -line.x());
      const Eigen::Vector2d gradient = gradients[i].cast<double>();
      const double norms = direction.norm() * gradient.norm();
      if (!(norms > 0.0) || std::abs(direction.dot(gradient)) < min_sin * norms) {
        ++stats.rejected_edge_along_epipolar;
        continue;
      }
    }
    free.push_back(i);
  }

  // Caps: the hard track limit, then what the next frame's tracking share of
  // the budget can afford at the measured cost per track.
  const int active_count = static_cast<int>(active.size());
  const int by_cap = std::max(0, options.max_active_tracks - active_count);
  int by_budget = std::numeric_limits<int>::max();
  if (budget_ns > 0 && tracking_ns_per_track > 0.0) {
    by_budget = std::max(0, TrackBudget(budget_ns, last_pyramid_ns) - active_count);
  }
  const int n = static_cast<int>(free.size());
  int keep = n;
  if (keep > by_cap) {
    stats.cut_new_points_cap = keep - by_cap;
    keep = by_cap;
  }
  if (keep > by_budget) {
    stats.cut_new_points_budget = keep - by_budget;
    keep = by_budget;
  }
  // An even subsample of the candidate list keeps the spread along chains.
  for (int k = 0; k < keep; ++k) {
    const std::size_t index =
        static_cast<std::size_t>((static_cast<long long>(k) * n) / std::max(1, keep));
    const std::size_t candidate = free[index];
    Track track;
    track.id = next_track_id++;
    track.observations.push_back({frame.sequence, candidates[candidate]});
    if (candidate < gradients.size()) {
      const float norm = gradients[candidate].norm();
      if (norm > 0.0F) track.edge_normal = gradients[candidate] / norm;
    }
    active.push_back(std::move(track));
  }
  stats.new_tracks = keep;
}

MapUpdate EdgePointFrontend::Impl::EstimatePending(FrontendStats* stats) {
  std::vector<Track> tracks = std::move(ended);
  ended.clear();
  std::sort(tracks.begin(), tracks.end(),
            [](const Track& a, const Track& b) { return a.id < b.id; });
  stats->estimated += static_cast<int>(tracks.size());
  std::vector<PointEstimate> estimates(tracks.size());
  ParallelFor(tracks.size(), options.num_threads, [&](std::size_t i) {
    std::vector<PointObservation> observations;
    observations.reserve(tracks[i].observations.size());
    for (const TrackObservation& o : tracks[i].observations) {
      // Every referenced camera is kept until no track needs it (PruneCameras).
      const CameraRecord& record = cameras.at(o.camera);
      observations.push_back(
          {o.pixel.cast<double>(), record.camera_from_world, tracks[i].edge_normal.cast<double>()});
    }
    estimates[i] = EstimatePoint(intrinsics, observations, options.estimation);
  });

  MapUpdate update;
  std::set<CameraId> referenced;
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    const PointEstimate& e = estimates[i];
    switch (e.status) {
      case EstimateStatus::kAccepted:
        break;
      case EstimateStatus::kTooFewObservations:
      case EstimateStatus::kDegenerate:
        ++stats->rejected_degenerate;
        continue;
      case EstimateStatus::kNonFinite:
        ++stats->rejected_non_finite;
        continue;
      case EstimateStatus::kSmallAngle:
        ++stats->rejected_small_angle;
        continue;
      case EstimateStatus::kBehindCamera:
        ++stats->rejected_behind_camera;
        continue;
      case EstimateStatus::kTooFar:
        ++stats->rejected_too_far;
        continue;
      case EstimateStatus::kReprojection:
        ++stats->rejected_reprojection;
        continue;
      case EstimateStatus::kUncertain:
        ++stats->rejected_uncertain;
        continue;
    }
    MapPoint point;
    point.id = next_point_id++;
    point.point_in_world = e.point_in_world;
    point.mean_reprojection_error_px = static_cast<float>(e.mean_reprojection_error_px);
    point.seen_by.reserve(tracks[i].observations.size());
    for (const TrackObservation& o : tracks[i].observations) {
      point.seen_by.push_back(o.camera);
      referenced.insert(o.camera);
    }
    update.points.push_back(std::move(point));
    ++stats->accepted;
  }
  for (CameraId id : referenced) {
    CameraRecord& record = cameras.at(id);
    if (record.sent) continue;
    record.sent = true;
    update.cameras.push_back(record.camera);
  }
  return update;
}

void EdgePointFrontend::Impl::PruneCameras() {
  std::optional<CameraId> oldest;
  auto consider = [&](const std::vector<Track>& tracks) {
    for (const Track& t : tracks) {
      const CameraId first = t.observations.front().camera;
      if (!oldest || first < *oldest) oldest = first;
    }
  };
  consider(active);
  consider(ended);
  if (!oldest) {
    cameras.clear();
    return;
  }
  cameras.erase(cameras.begin(), cameras.lower_bound(*oldest));
}

}  // namespace edgecarve
