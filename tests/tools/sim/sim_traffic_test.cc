// The movers of --traffic: their ground-truth boxes hold their geometry,
// every kind of motion occurs, and the lidar sees them where they are.
#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

#include "tools/sim/simulator.h"

namespace edgecarve::sim {
namespace {

SimOptions TrafficDrive() {
  SimOptions options;
  options.frames = 60;
  options.seed = 3;
  options.traffic = true;
  options.lidar_azimuth_steps = 300;
  return options;
}

// Whether p lies in the box (forward, left, up axes at yaw), with a margin.
bool InBox(const MoverBox& b, const Eigen::Vector3d& p, double margin) {
  const Eigen::Vector3d d = p - b.center;
  const double c = std::cos(b.yaw_rad), s = std::sin(b.yaw_rad);
  const Eigen::Vector3d local(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
  return (local.cwiseAbs() - 0.5 * b.size).maxCoeff() <= margin;
}

TEST(SimTraffic, BoxesHoldTheMoversAndEveryMotionOccurs) {
  Simulator sim(TrafficDrive());
  std::set<int> seen;
  std::map<int, Eigen::Vector3d> first_center;
  std::map<int, double> travelled;
  for (int k = 0; k < sim.NumFrames(); k += 3) {
    sim.PrepareFrame(k);
    const Traffic* traffic = sim.GetTraffic();
    ASSERT_NE(traffic, nullptr);
    for (const MoverBox& b : traffic->Boxes()) {
      seen.insert(b.id);
      ASSERT_TRUE(traffic->Present(b.id));
      for (const Eigen::Vector3d& v : traffic->World(b.id).vertices) {
        ASSERT_TRUE(InBox(b, v, 1e-6)) << "mover " << b.id << " frame " << k;
      }
      if (!first_center.count(b.id)) first_center[b.id] = b.center;
      travelled[b.id] = (b.center - first_center[b.id]).norm();
      EXPECT_EQ(b.kind == MoverKind::kPedestrian, b.size.z() > 1.6 && b.size.x() < 1.0);
    }
  }
  // Oncoming car, two cars ahead, the crossing car, the pedestrian.
  EXPECT_EQ(seen.size(), 5u);
  for (const auto& [id, d] : travelled) EXPECT_GT(d, 1.0) << "mover " << id << " did not move";
}

// Above the road (10 cm): the road under a box is not the mover.
bool OnMover(const MoverBox& b, const Eigen::Vector3d& p) {
  return InBox(b, p, 0.02) && p.z() > b.center.z() - 0.5 * b.size.z() + 0.1;
}

TEST(SimTraffic, LidarSeesTheMoversAtTheirCurrentPlace) {
  Simulator sim(TrafficDrive());
  sim.PrepareFrame(10);
  std::vector<LidarPoint> points;
  sim.ScanLidar(&points);
  const std::vector<MoverBox> boxes = sim.GetTraffic()->Boxes();
  int on_movers = 0;
  for (const LidarPoint& p : points) {
    const Eigen::Vector3d w = sim.WorldFromVelodyne() * p.point_in_velodyne.cast<double>();
    for (const MoverBox& b : boxes) on_movers += OnMover(b, w) ? 1 : 0;
  }
  EXPECT_GT(on_movers, 100);
  // Without traffic the same street has no returns there.
  SimOptions still = TrafficDrive();
  still.traffic = false;
  Simulator empty(still);
  empty.PrepareFrame(10);
  empty.ScanLidar(&points);
  int in_boxes = 0;
  for (const LidarPoint& p : points) {
    const Eigen::Vector3d w = empty.WorldFromVelodyne() * p.point_in_velodyne.cast<double>();
    for (const MoverBox& b : boxes) in_boxes += OnMover(b, w) ? 1 : 0;
  }
  EXPECT_LT(in_boxes, on_movers / 4);
}

}  // namespace
}  // namespace edgecarve::sim
