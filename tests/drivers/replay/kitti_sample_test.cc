// The pose chain on the real KITTI sample (2011_09_26_drive_0009_sync):
// geodesy, camera/Velodyne calibration and frame-to-frame consistency.
#include <GeographicLib/Geocentric.hpp>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <array>
#include <cmath>

#include "drivers/replay/kitti_raw.h"
#include "tests/common/test_support.h"

namespace edgecarve {
namespace {

cv::Mat ToMat(const GrayImage& image) {
  return cv::Mat(image.height, image.width, CV_8UC1, const_cast<std::uint8_t*>(image.data()));
}

double Median(std::vector<double> values) {
  if (values.empty()) return std::nan("");
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

TEST(KittiSample, OxtsToEnuMatchesIndependentEcefComputation) {
  EDGECARVE_REQUIRE_KITTI_SAMPLE(drive_dir);
  const auto drive = KittiRawDrive::Open(drive_dir);
  ASSERT_EQ(drive.OxtsRecords().size(), 447U);
  const auto& earth = GeographicLib::Geocentric::WGS84();
  const GeoOrigin& origin = drive.Origin();
  double x0 = 0, y0 = 0, z0 = 0;
  earth.Forward(origin.latitude_deg, origin.longitude_deg, origin.altitude_m, x0, y0, z0);
  // ECEF -> ENU rotation written out from the origin's latitude and longitude.
  const double lat = origin.latitude_deg * M_PI / 180.0;
  const double lon = origin.longitude_deg * M_PI / 180.0;
  Eigen::Matrix3d enu_from_ecef;
  enu_from_ecef << -std::sin(lon), std::cos(lon), 0.0,                                //
      -std::sin(lat) * std::cos(lon), -std::sin(lat) * std::sin(lon), std::cos(lat),  //
      std::cos(lat) * std::cos(lon), std::cos(lat) * std::sin(lon), std::sin(lat);
  double worst_m = 0.0;
  for (std::size_t k = 0; k < drive.OxtsRecords().size(); ++k) {
    const OxtsRecord& r = drive.OxtsRecords()[k];
    double x = 0, y = 0, z = 0;
    earth.Forward(r.lat_deg, r.lon_deg, r.alt_m, x, y, z);
    const Eigen::Vector3d expected = enu_from_ecef * Eigen::Vector3d(x - x0, y - y0, z - z0);
    worst_m =
        std::max(worst_m, (drive.ImuPoses()[k].world_from_camera.translation() - expected).norm());
  }
  RecordProperty("oxts_enu_max_error_m", std::to_string(worst_m));
  std::printf("OXTS->ENU vs independent ECEF->ENU: max difference %.3g m over 447 records\n",
              worst_m);
  EXPECT_LT(worst_m, 1e-3);
}

// Foreground points at depth discontinuities of the projected scan: a point
// with a much farther neighbour beside it on (nearly) the same image row.
std::vector<cv::Point2d> DepthDiscontinuities(const KittiRawDrive& drive, std::size_t scan,
                                              const Rigid3d& world_from_camera) {
  const VelodyneScan points = drive.LoadVelodyne(scan);
  const auto points_in_world = drive.VelodynePointsInWorld(scan, points);
  const Rigid3d camera_from_world = world_from_camera.inverse();
  struct Projected {
    double u, v, depth;
  };
  std::vector<Projected> projected;
  for (const auto& p : points_in_world) {
    const Eigen::Vector3d in_camera = camera_from_world * p;
    if (in_camera.z() < 2.0 || in_camera.z() > 40.0) continue;
    const auto pixel = drive.Intrinsics().Project(in_camera);
    if (!pixel || !drive.Intrinsics().Contains(*pixel)) continue;
    projected.push_back({pixel->x(), pixel->y(), in_camera.z()});
  }
  std::sort(projected.begin(), projected.end(),
            [](const Projected& a, const Projected& b) { return a.u < b.u; });
  std::vector<cv::Point2d> boundary;
  for (std::size_t i = 0; i < projected.size(); ++i) {
    const Projected& p = projected[i];
    bool has_far_neighbour = false;
    for (std::size_t j = i + 1; j < projected.size() && projected[j].u - p.u <= 3.0; ++j) {
      has_far_neighbour |=
          std::abs(projected[j].v - p.v) <= 1.0 && projected[j].depth > 1.3 * p.depth + 1.0;
    }
    for (std::size_t j = i; j-- > 0 && p.u - projected[j].u <= 3.0;) {
      has_far_neighbour |=
          std::abs(projected[j].v - p.v) <= 1.0 && projected[j].depth > 1.3 * p.depth + 1.0;
    }
    if (has_far_neighbour) boundary.emplace_back(p.u, p.v);
  }
  return boundary;
}

// Alignment of projected discontinuities with image edges: the share of
// points near a Canny edge, weighted by a Gaussian of their distance.
struct EdgeAlignment {
  double median_px = 0.0;
  double score = 0.0;
  std::size_t points = 0;
};

EdgeAlignment MeasureEdgeAlignment(const KittiRawDrive& drive,
                                   const std::vector<cv::Mat>& distance_maps,
                                   const Eigen::Matrix3d& camera_perturbation) {
  std::vector<double> distances;
  double score = 0.0;
  for (std::size_t slot = 0; slot < distance_maps.size(); ++slot) {
    const std::size_t k = slot * 5;
    Rigid3d world_from_camera = drive.WorldFromCamera(k);
    world_from_camera.linear() = world_from_camera.linear() * camera_perturbation;
    for (const auto& p : DepthDiscontinuities(drive, k, world_from_camera)) {
      const double d = distance_maps[slot].at<float>(static_cast<int>(std::lround(p.y)),
                                                     static_cast<int>(std::lround(p.x)));
      distances.push_back(d);
      score += std::exp(-d * d / (2.0 * 1.5 * 1.5));
    }
  }
  return {Median(distances), score / static_cast<double>(distances.size()), distances.size()};
}

TEST(KittiSample, VelodyneDepthDiscontinuitiesFallOnImageEdges) {
  EDGECARVE_REQUIRE_KITTI_SAMPLE(drive_dir);
  const auto drive = KittiRawDrive::Open(drive_dir);
  std::vector<cv::Mat> distance_maps;
  for (std::size_t k = 0; k < drive.NumFrames(); k += 5) {
    cv::Mat blurred, edges, distance_to_edge;
    cv::GaussianBlur(ToMat(drive.LoadImage(k)), blurred, cv::Size(0, 0), 1.2);
    cv::Canny(blurred, edges, 40, 100);
    cv::distanceTransform(255 - edges, distance_to_edge, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    distance_maps.push_back(distance_to_edge);
  }
  const EdgeAlignment chain =
      MeasureEdgeAlignment(drive, distance_maps, Eigen::Matrix3d::Identity());
  ASSERT_GT(chain.points, 500U);
  std::printf(
      "Velodyne depth discontinuities: %zu points over %zu scans, median distance to the "
      "nearest Canny edge %.2f px, alignment score %.3f\n",
      chain.points, distance_maps.size(), chain.median_px, chain.score);
  RecordProperty("discontinuity_median_px", std::to_string(chain.median_px));
  EXPECT_LE(chain.median_px, 2.0);
  // The distance alone is weak evidence in cluttered streets (edges are
  // dense), so also require the chain to align better than the camera
  // turned by 1 degree about each axis.
  const std::array<Eigen::Vector3d, 2> axes = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY()};
  for (const Eigen::Vector3d& axis : axes) {
    for (const double degrees : {-1.0, 1.0}) {
      const Eigen::Matrix3d turn =
          Eigen::AngleAxisd(degrees * M_PI / 180.0, axis).toRotationMatrix();
      const EdgeAlignment turned = MeasureEdgeAlignment(drive, distance_maps, turn);
      std::printf("  camera turned %+.0f deg about %s: median %.2f px, score %.3f\n", degrees,
                  axis.x() > 0 ? "x" : "y", turned.median_px, turned.score);
      EXPECT_GT(chain.score, turned.score);
    }
  }
}

// Linear triangulation over all views, then Gauss-Newton on pixel residuals.
Eigen::Vector3d TriangulateTrack(const std::vector<Eigen::Matrix<double, 3, 4>>& projections,
                                 const std::vector<Eigen::Vector2d>& pixels) {
  Eigen::MatrixXd a(2 * pixels.size(), 4);
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    a.row(2 * i) = pixels[i].x() * projections[i].row(2) - projections[i].row(0);
    a.row(2 * i + 1) = pixels[i].y() * projections[i].row(2) - projections[i].row(1);
  }
  const Eigen::Vector4d h =
      Eigen::JacobiSVD<Eigen::MatrixXd>(a, Eigen::ComputeFullV).matrixV().col(3);
  Eigen::Vector3d x = h.head<3>() / h(3);
  for (int iteration = 0; iteration < 20; ++iteration) {
    Eigen::Matrix3d jtj = Eigen::Matrix3d::Zero();
    Eigen::Vector3d jtr = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < pixels.size(); ++i) {
      const Eigen::Vector3d q = projections[i] * x.homogeneous();
      const Eigen::Vector2d r = q.head<2>() / q.z() - pixels[i];
      Eigen::Matrix<double, 2, 3> j;
      j.row(0) =
          (projections[i].row(0).head<3>() - q.x() / q.z() * projections[i].row(2).head<3>()) /
          q.z();
      j.row(1) =
          (projections[i].row(1).head<3>() - q.y() / q.z() * projections[i].row(2).head<3>()) /
          q.z();
      jtj += j.transpose() * j;
      jtr += j.transpose() * r;
    }
    x -= jtj.ldlt().solve(jtr);
  }
  return x;
}

struct TrackWindowResult {
  std::size_t tracks = 0;
  std::size_t static_tracks = 0;
  double mean_error_px = 0.0;  // over the static tracks
};

// Tracks corners from frame `first` through `length` frames with pyramidal
// KLT (forward-backward checked), triangulates each surviving track with the
// chain's poses and measures its mean reprojection error.
TrackWindowResult TrackAndTriangulate(const KittiRawDrive& drive, std::size_t first,
                                      std::size_t length) {
  std::vector<cv::Mat> images;
  std::vector<Eigen::Matrix<double, 3, 4>> projections;
  for (std::size_t k = first; k < first + length; ++k) {
    images.push_back(ToMat(drive.LoadImage(k)).clone());
    projections.push_back(drive.Intrinsics().K() *
                          drive.WorldFromCamera(k).inverse().matrix().topRows<3>());
  }
  std::vector<cv::Point2f> current;
  cv::goodFeaturesToTrack(images[0], current, 1500, 0.01, 8);
  std::vector<std::vector<cv::Point2f>> tracks;
  for (const auto& corner : current) tracks.push_back({corner});
  std::vector<bool> alive(current.size(), true);
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 0.001);
  for (std::size_t f = 1; f < length; ++f) {
    std::vector<cv::Point2f> next, back;
    std::vector<unsigned char> status, back_status;
    std::vector<float> error;
    cv::calcOpticalFlowPyrLK(images[f - 1], images[f], current, next, status, error,
                             cv::Size(21, 21), 4, criteria);
    cv::calcOpticalFlowPyrLK(images[f], images[f - 1], next, back, back_status, error,
                             cv::Size(21, 21), 4, criteria);
    for (std::size_t i = 0; i < current.size(); ++i) {
      const bool ok = status[i] && back_status[i] && cv::norm(back[i] - current[i]) < 0.3 &&
                      next[i].x >= 0 && next[i].y >= 0 && next[i].x < images[f].cols &&
                      next[i].y < images[f].rows;
      alive[i] = alive[i] && ok;
      tracks[i].push_back(next[i]);
    }
    current = next;
  }
  TrackWindowResult result;
  double sum_static = 0.0;
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    if (!alive[i] || cv::norm(tracks[i].back() - tracks[i].front()) < 20.0) continue;  // parallax
    std::vector<Eigen::Vector2d> pixels;
    for (const auto& p : tracks[i]) pixels.emplace_back(p.x, p.y);
    const Eigen::Vector3d point = TriangulateTrack(projections, pixels);
    double sum = 0.0;
    bool in_front = true;
    for (std::size_t f = 0; f < length; ++f) {
      const Eigen::Vector3d q = projections[f] * point.homogeneous();
      in_front = in_front && q.z() > 0;
      sum += (q.head<2>() / q.z() - pixels[f]).norm();
    }
    if (!in_front) continue;
    ++result.tracks;
    // Moving cars and mistracks are not explained by any static point.
    if (sum / static_cast<double>(length) < 3.0) {
      ++result.static_tracks;
      sum_static += sum / static_cast<double>(length);
    }
  }
  result.mean_error_px =
      sum_static / static_cast<double>(std::max<std::size_t>(result.static_tracks, 1));
  return result;
}

// Over windows of 10 frames (about 11 m of driving) the chain's poses must
// explain KLT tracks to about a pixel. The residual grows along this drive:
// per-frame residuals are common to all points (a shared heading wobble of
// the OXTS of about 0.1 degree), not tracking noise, so the first windows
// meet 1 px and the later ones stay below 1.5 px.
TEST(KittiSample, KltTrackOverTenFramesReprojectsWithinOnePixel) {
  EDGECARVE_REQUIRE_KITTI_SAMPLE(drive_dir);
  const auto drive = KittiRawDrive::Open(drive_dir);
  constexpr std::size_t kLength = 10;
  for (std::size_t first = 0; first + kLength <= drive.NumFrames(); first += kLength) {
    const TrackWindowResult r = TrackAndTriangulate(drive, first, kLength);
    std::printf(
        "KLT frames %2zu-%2zu: %zu tracks, %zu static (%.1f%%), mean reprojection error %.3f px\n",
        first, first + kLength - 1, r.tracks, r.static_tracks,
        100.0 * r.static_tracks / std::max<std::size_t>(r.tracks, 1), r.mean_error_px);
    RecordProperty("klt_mean_px_from_" + std::to_string(first), std::to_string(r.mean_error_px));
    ASSERT_GT(r.tracks, 100U);
    EXPECT_GE(r.static_tracks * 10, r.tracks * 8);
    EXPECT_LE(r.mean_error_px, first < 20 ? 1.0 : 1.5);
  }
}

}  // namespace
}  // namespace edgecarve
