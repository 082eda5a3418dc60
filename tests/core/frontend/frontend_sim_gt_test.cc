// The front-end against exact ground truth: a drive from the synthetic
// generator (exact poses in the OXTS files, an oncoming car that is not part
// of the static ground-truth mesh).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <limits>
#include <map>
#include <vector>

#include "core/frontend/edge_point_frontend.h"
#include "core/mesh/ply.h"
#include "drivers/replay/kitti_raw.h"
#include "tests/common/test_support.h"
#include "tools/eval/distance.h"
#include "tools/sim/simulator.h"

namespace edgecarve {
namespace {

constexpr int kFrames = 31;

sim::SimOptions DriveOptions() {
  sim::SimOptions options;
  options.seed = 4;
  options.frames = kFrames;
  options.moving_car = true;
  options.lidar = false;
  return options;
}

TriangleMesh ToTriangleMesh(const sim::SceneMesh& scene) {
  TriangleMesh mesh;
  mesh.vertices = scene.vertices;
  for (const auto& t : scene.triangles) mesh.triangles.push_back(t.v);
  return mesh;
}

// True when the ray from `origin` through `target` hits a triangle of the
// mesh anywhere in front of the origin (Moller-Trumbore): the track started
// on the car, wherever its (wrong) triangulation put the point.
bool RayHits(const TriangleMesh& mesh, const Eigen::Vector3d& origin,
             const Eigen::Vector3d& target) {
  const Eigen::Vector3d dir = target - origin;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d& a = mesh.vertices[t[0]];
    const Eigen::Vector3d e1 = mesh.vertices[t[1]] - a;
    const Eigen::Vector3d e2 = mesh.vertices[t[2]] - a;
    const Eigen::Vector3d p = dir.cross(e2);
    const double det = e1.dot(p);
    if (std::abs(det) < 1e-12) continue;
    const Eigen::Vector3d s = origin - a;
    const double u = s.dot(p) / det;
    if (u < 0.0 || u > 1.0) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = dir.dot(q) / det;
    if (v < 0.0 || u + v > 1.0) continue;
    const double t_hit = e2.dot(q) / det;
    if (t_hit > 0.0) return true;
  }
  return false;
}

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// The generated drive, shared by the tests of this file (rendering takes a
// few seconds).
struct GeneratedDrive {
  std::filesystem::path drive_dir;
  std::vector<TriangleMesh> car_at;  // the moving car at every frame
  TriangleMesh static_scene;
};

const GeneratedDrive& Generated() {
  // Created by the first test that needs it, removed at exit.
  static const testing::TempDir dir;
  static const GeneratedDrive generated = [] {
    GeneratedDrive g;
    const sim::SimOptions options = DriveOptions();
    g.drive_dir = sim::WriteDrive(options, dir.path()).drive_dir;
    g.static_scene = ReadPlyFile(g.drive_dir / "gt_mesh.ply");
    // The same deterministic simulation, replayed for the car's placement.
    sim::Simulator simulator(options);
    for (int k = 0; k < kFrames; ++k) {
      simulator.PrepareFrame(k);
      g.car_at.push_back(ToTriangleMesh(simulator.MovingCar()));
    }
    return g;
  }();
  return generated;
}

struct GroundTruthResult {
  std::size_t points = 0;
  std::size_t points_within_20m = 0;
  double median_within_20m_m = 0.0;
  int farther_than_half_metre = 0;
  int on_car = 0;
  int frames_with_car = 0;
  FrontendStats totals;
};

GroundTruthResult RunAgainstGroundTruth(const FrontendOptions& options) {
  const GeneratedDrive& g = Generated();
  const KittiRawDrive drive = KittiRawDrive::Open(g.drive_dir);
  EXPECT_EQ(drive.NumFrames(), static_cast<std::size_t>(kFrames));
  EdgePointFrontend frontend(options, drive.Intrinsics());
  std::vector<MapPoint> points;
  std::map<CameraId, Eigen::Vector3d> centres;
  auto take = [&](const MapUpdate& update) {
    for (const MapCamera& c : update.cameras) centres[c.id] = c.world_from_camera.translation();
    points.insert(points.end(), update.points.begin(), update.points.end());
  };
  std::map<CameraId, int> frame_of_camera;
  for (std::size_t i = 0; i < drive.NumFrames(); ++i) {
    Frame frame;
    frame.sequence = drive.FileIndex(i);
    frame.time_ns = drive.FrameTime(i);
    frame.image = drive.LoadImage(i);
    frame_of_camera[frame.sequence] = static_cast<int>(i);
    const FrontendResult result = frontend.ProcessFrame(frame, drive.WorldFromCamera(i));
    if (result.update) take(*result.update);
  }
  take(frontend.Finish());

  GroundTruthResult r;
  r.totals = frontend.Totals();
  r.points = points.size();
  // The car must really be in view, or the on-car count proves nothing.
  for (int k = 0; k < kFrames; ++k) {
    const Rigid3d camera_from_world = drive.WorldFromCamera(static_cast<std::size_t>(k)).inverse();
    int visible = 0;
    for (const Eigen::Vector3d& v : g.car_at[k].vertices) {
      const Eigen::Vector3d pc = camera_from_world * v;
      const auto pixel = drive.Intrinsics().Project(pc);
      if (pixel && pc.z() < 40.0 && drive.Intrinsics().Contains(*pixel)) ++visible;
    }
    if (visible > 0) ++r.frames_with_car;
  }
  const eval::TriangleDistance static_scene(g.static_scene);
  std::vector<double> near_distances;
  for (const MapPoint& p : points) {
    double range = std::numeric_limits<double>::infinity();
    for (CameraId c : p.seen_by) range = std::min(range, (centres.at(c) - p.point_in_world).norm());
    const double d = static_scene.Nearest(p.point_in_world, 5.0).distance;
    if (range <= 20.0) near_distances.push_back(d);
    if (d > 0.5) ++r.farther_than_half_metre;
    const int k = frame_of_camera.at(p.seen_by.front());
    const Eigen::Vector3d centre = centres.at(p.seen_by.front());
    if (RayHits(g.car_at[k], centre, p.point_in_world)) ++r.on_car;
  }
  r.points_within_20m = near_distances.size();
  r.median_within_20m_m = near_distances.empty() ? 0.0 : Median(near_distances);
  std::printf(
      "sim: %zu points (%zu within 20 m), median distance %.4f m, %d farther than 0.5 m, "
      "%d on the moving car (in view in %d frames), %d epipolar rejections\n",
      r.points, r.points_within_20m, r.median_within_20m_m, r.farther_than_half_metre, r.on_car,
      r.frames_with_car, r.totals.rejected_epipolar);
  return r;
}

// The bounds on this drive: median distance <= 0.05 m within 20 m,
// fewer than 1 % of all accepted points beyond 0.5 m, no point of the car.
constexpr double kMaxMedianWithin20m = 0.05;
constexpr double kMaxFractionBeyondHalfMetre = 0.01;

TEST(FrontendSimGroundTruthTest, PointCloudBoundMeetsTheGroundTruthBounds) {
  // The point-cloud uncertainty bound, 0.16 m (the library default, 1.0 m,
  // is the mapping one: it keeps farther points whose rays carve free space,
  // docs/CARVING.md). Measured: 4481 points, median 0.031 m, 35 (0.78 %)
  // beyond 0.5 m, none on the car (docs/FRONTEND.md).
  FrontendOptions options;
  options.estimation.max_position_sigma_m = 0.16;
  const GroundTruthResult r = RunAgainstGroundTruth(options);
  RecordProperty("median_within_20m_m", std::to_string(r.median_within_20m_m));
  RecordProperty("farther_than_half_metre", std::to_string(r.farther_than_half_metre));
  RecordProperty("points", std::to_string(r.points));
  RecordProperty("on_car", std::to_string(r.on_car));
  ASSERT_GT(r.points, 3000U);
  EXPECT_GE(r.frames_with_car, 5);
  // Both tests that make the bound: the forward-backward check and the
  // position uncertainty each reject points here.
  EXPECT_GT(r.totals.rejected_forward_backward, 0);
  EXPECT_GT(r.totals.rejected_uncertain, 0);
  EXPECT_LE(r.median_within_20m_m, kMaxMedianWithin20m);
  EXPECT_LT(r.farther_than_half_metre, kMaxFractionBeyondHalfMetre * static_cast<double>(r.points));
  EXPECT_EQ(r.on_car, 0);
}

}  // namespace
}  // namespace edgecarve
