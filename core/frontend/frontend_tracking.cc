// Tracking stage of EdgePointFrontend: budget cap, pyramidal KLT, filters.
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "core/frontend/epipolar.h"
#include "core/frontend/frontend_impl.h"

namespace edgecarve {
namespace {

// Midpoint of the shortest segment between two rays; nullopt when they are
// parallel or meet behind either origin.
std::optional<Eigen::Vector3d> RayMidpoint(const Eigen::Vector3d& ca, const Eigen::Vector3d& da,
                                           const Eigen::Vector3d& cb, const Eigen::Vector3d& db) {
  const Eigen::Vector3d w = ca - cb;
  const double a = da.dot(da), b = da.dot(db), c = db.dot(db), d = da.dot(w), e = db.dot(w);
  const double denom = a * c - b * b;
  if (!(denom > 1e-12 * a * c)) return std::nullopt;
  const double s = (b * e - c * d) / denom;
  const double t = (a * e - b * d) / denom;
  if (!(s > 0.0 && t > 0.0)) return std::nullopt;
  return Eigen::Vector3d(0.5 * (ca + s * da + cb + t * db));
}

// Distance between a track's start and where tracking back from its match
// lands. For an edge-point (non-zero normal) the component along the edge
// counts along_edge_factor times less: there KLT slides without a real
// mismatch.
double ForwardBackwardError(const cv::Point2f& back, const cv::Point2f& start,
                            const Eigen::Vector2f& edge_normal, double along_edge_factor) {
  const Eigen::Vector2d error(back.x - start.x, back.y - start.y);
  const double norm = edge_normal.norm();
  if (!(norm > 0.0F) || !(along_edge_factor > 1.0)) return error.norm();
  const Eigen::Vector2d n = edge_normal.cast<double>() / norm;
  const double across = n.dot(error);
  const double along = (error - across * n).norm() / along_edge_factor;
  return std::hypot(across, along);
}

}  // namespace

Eigen::Vector2f EdgePointFrontend::Impl::PredictPixel(const Track& track,
                                                      const Rigid3d& camera_from_world,
                                                      bool* from_depth) const {
  *from_depth = false;
  const TrackObservation& last = track.observations.back();
  const CameraRecord& last_camera = cameras.at(last.camera);
  const Eigen::Vector3d last_ray = last_camera.camera.world_from_camera.linear() *
                                   intrinsics.Unproject(last.pixel.cast<double>());
  std::optional<Eigen::Vector2d> predicted;
  if (track.observations.size() >= 2) {
    const TrackObservation& before = track.observations[track.observations.size() - 2];
    const CameraRecord& before_camera = cameras.at(before.camera);
    const Eigen::Vector3d before_ray = before_camera.camera.world_from_camera.linear() *
                                       intrinsics.Unproject(before.pixel.cast<double>());
    const auto point = RayMidpoint(before_camera.camera.world_from_camera.translation(), before_ray,
                                   last_camera.camera.world_from_camera.translation(), last_ray);
    if (point) predicted = intrinsics.Project(camera_from_world * *point);
    *from_depth = predicted.has_value();
  }
  if (!predicted) {
    // Infinitely far point: only the rotation moves it.
    predicted = intrinsics.Project(camera_from_world.linear() * last_ray);
  }
  if (!predicted || !predicted->allFinite() || !intrinsics.Contains(*predicted)) {
    *from_depth = false;
    return last.pixel;
  }
  return predicted->cast<float>();
}

int EdgePointFrontend::Impl::TrackBudget(DurationNs budget_ns, DurationNs pyramid_ns) const {
  int allowed = options.max_active_tracks;
  if (budget_ns > 0 && tracking_ns_per_track > 0.0) {
    const double available = static_cast<double>(budget_ns) * options.budget_tracking_share -
                             static_cast<double>(pyramid_ns);
    const double by_time = std::floor(std::max(0.0, available) / tracking_ns_per_track);
    allowed = static_cast<int>(std::min<double>(allowed, by_time));
  }
  return allowed;
}

void EdgePointFrontend::Impl::EndTrack(Track&& track, FrontendStats* stats) {
  if (static_cast<int>(track.observations.size()) >= options.filters.min_track_length) {
    ended.push_back(std::move(track));
  } else {
    ++stats->discarded_short;
  }
}

void EdgePointFrontend::Impl::EndLongTracks(FrontendStats* stats) {
  const int max_length = options.filters.max_track_length;
  if (max_length <= 0) return;
  std::vector<Track> keep;
  keep.reserve(active.size());
  for (Track& track : active) {
    if (static_cast<int>(track.observations.size()) >= max_length) {
      ++stats->ended_max_length;
      EndTrack(std::move(track), stats);
    } else {
      keep.push_back(std::move(track));
    }
  }
  active = std::move(keep);
}

void EdgePointFrontend::Impl::TrackActive(const std::vector<cv::Mat>& pyramid, const Frame& frame,
                                          const Rigid3d& world_from_camera, DurationNs budget_ns,
                                          FrontendResult* result) {
  FrontendStats& stats = result->stats;
  // Budget: active is in creation order, so the youngest tracks are cut.
  const int allowed = TrackBudget(budget_ns, result->timings.pyramid_ns);
  if (static_cast<int>(active.size()) > allowed) {
    for (std::size_t i = static_cast<std::size_t>(allowed); i < active.size(); ++i) {
      ++stats.cut_tracks_budget;
      EndTrack(std::move(active[i]), &stats);
    }
    active.resize(static_cast<std::size_t>(allowed));
  }
  if (active.empty()) return;

  const StageClock start = StageClock::Now();
  std::vector<cv::Point2f> previous_points;
  previous_points.reserve(active.size());
  for (const Track& track : active) {
    const Eigen::Vector2f& p = track.observations.back().pixel;
    previous_points.emplace_back(p.x(), p.y());
  }
  const KltOptions& klt = options.klt;
  const cv::Size window(klt.window_px, klt.window_px);
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
                                  klt.max_iterations, klt.epsilon_px);
  // Start points, and which tracks can skip the coarse pyramid levels.
  std::vector<cv::Point2f> points(previous_points);
  std::vector<std::size_t> groups[2];  // [0]: all levels, [1]: predicted_max_level
  const Rigid3d camera_from_world = world_from_camera.inverse();
  for (std::size_t i = 0; i < active.size(); ++i) {
    bool from_depth = false;
    if (klt.predict_from_poses) {
      const Eigen::Vector2f p = PredictPixel(active[i], camera_from_world, &from_depth);
      points[i] = cv::Point2f(p.x(), p.y());
    }
    groups[from_depth ? 1 : 0].push_back(i);
  }
  std::vector<std::uint8_t> status(active.size(), 0);
  std::vector<cv::Point2f> back_points(previous_points);
  std::vector<std::uint8_t> back_status(active.size(), 0);
  const int flags = klt.predict_from_poses ? cv::OPTFLOW_USE_INITIAL_FLOW : 0;
  for (int g = 0; g < 2; ++g) {
    const std::vector<std::size_t>& group = groups[g];
    if (group.empty()) continue;
    const int levels = g == 0 ? klt.max_level : klt.predicted_max_level;
    std::vector<cv::Point2f> from, to;
    from.reserve(group.size());
    to.reserve(group.size());
    for (std::size_t i : group) {
      from.push_back(previous_points[i]);
      to.push_back(points[i]);
    }
    std::vector<std::uint8_t> ok;
    std::vector<float> error;
    cv::calcOpticalFlowPyrLK(previous_pyramid, pyramid, from, to, ok, error, window, levels,
                             criteria, flags, klt.min_eigen_threshold);
    for (std::size_t j = 0; j < group.size(); ++j) {
      points[group[j]] = to[j];
      status[group[j]] = ok[j];
    }
    if (klt.forward_backward_check) {
      std::vector<cv::Point2f> back(from);
      cv::calcOpticalFlowPyrLK(pyramid, previous_pyramid, to, back, ok, error, window, levels,
                               criteria, cv::OPTFLOW_USE_INITIAL_FLOW, klt.min_eigen_threshold);
      for (std::size_t j = 0; j < group.size(); ++j) {
        back_points[group[j]] = back[j];
        back_status[group[j]] = ok[j];
      }
    }
  }
  const StageClock after_klt = StageClock::Now();
  after_klt.AddSince(start, &result->timings.tracking_ns, &result->timings.tracking_cpu_ns);
  tracking_ns_per_track =
      static_cast<double>(result->timings.tracking_ns) / static_cast<double>(active.size());

  const TrackFilterOptions& f = options.filters;
  const bool epipolar_defined =
      (world_from_camera.translation() - previous_world_from_camera.translation()).norm() >=
      f.min_epipolar_baseline_m;
  const Eigen::Matrix3d fundamental =
      FundamentalFromPoses(intrinsics, previous_world_from_camera, world_from_camera);
  const double max_x = intrinsics.width - 1.0 - f.border_px;
  const double max_y = intrinsics.height - 1.0 - f.border_px;
  std::vector<Track> keep;
  keep.reserve(active.size());
  for (std::size_t i = 0; i < active.size(); ++i) {
    const Eigen::Vector2d before(previous_points[i].x, previous_points[i].y);
    const Eigen::Vector2d after(points[i].x, points[i].y);
    bool ok = true;
    if (status[i] == 0 || !after.allFinite() || after.x() < f.border_px ||
        after.y() < f.border_px || after.x() > max_x || after.y() > max_y) {
      ++stats.lost_klt;
      ok = false;
    } else if (klt.forward_backward_check &&
               (back_status[i] == 0 ||
                ForwardBackwardError(back_points[i], previous_points[i], active[i].edge_normal,
                                     klt.forward_backward_along_edge_factor) >
                    klt.forward_backward_max_px)) {
      ++stats.rejected_forward_backward;
      ok = false;
    } else if (epipolar_defined &&
               !(EpipolarDistance(fundamental, before, after) <= f.max_epipolar_distance_px)) {
      ++stats.rejected_epipolar;
      ok = false;
    } else if ((after - before).norm() < f.min_displacement_px) {
      ++stats.ended_small_motion;
      ok = false;
    }
    if (ok) {
      ++stats.tracked;
      active[i].observations.push_back({frame.sequence, after.cast<float>()});
      keep.push_back(std::move(active[i]));
    } else {
      EndTrack(std::move(active[i]), &stats);
    }
  }
  active = std::move(keep);
  StageClock::Now().AddSince(after_klt, &result->timings.filtering_ns,
                             &result->timings.filtering_cpu_ns);
}

}  // namespace edgecarve
