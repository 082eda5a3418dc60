// The vehicle's path: an arc-length parametrised chain of straight and
// circular segments in the horizontal plane of the world frame, generated
// lazily from a seed so that a path of any length needs constant memory.
//
// Lateral offsets d are measured to the left of the path (the ego lane's
// centre line); the road surface is at z = road_z of the caller.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <deque>
#include <vector>

#include "tools/sim/random.h"
#include "tools/sim/sim_options.h"

namespace edgecarve::sim {

struct PathPoint {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  double heading = 0.0;    // rad, ENU, 0 = east, counter-clockwise
  double curvature = 0.0;  // 1/m, positive = turning left

  Eigen::Vector2d Tangent() const { return {std::cos(heading), std::sin(heading)}; }
  Eigen::Vector2d Left() const { return {-std::sin(heading), std::cos(heading)}; }
  Eigen::Vector2d Offset(double d) const { return position + d * Left(); }
};

// A 90-degree junction turn (PathShape::kJunctionTurns): the arc from
// arc_start to arc_end, the tangents before and after.
struct Junction {
  double s_start = 0.0, s_end = 0.0;
  Eigen::Vector2d arc_start = Eigen::Vector2d::Zero(), arc_end = Eigen::Vector2d::Zero();
  Eigen::Vector2d t_in = Eigen::Vector2d::UnitX(), t_out = Eigen::Vector2d::UnitY();
  double turn_sign = 1.0;  // +1 left turn, -1 right turn
};

class Path {
 public:
  Path(PathShape shape, std::uint64_t seed, double initial_heading_rad, double turn_radius_m);

  // Point at arc length s (s < 0 extends the first segment straight backwards).
  // Generates segments as needed, so it is not const.
  PathPoint At(double s);
  // Segment boundaries in (s0, s1), for sampling strips exactly at kinks.
  void BoundariesBetween(double s0, double s1, std::vector<double>* out);
  // Junction turns whose arcs overlap [s0, s1].
  void JunctionsBetween(double s0, double s1, std::vector<Junction>* out);
  bool IsJunctionTurn(double s);
  // Forgets segments that end before s (memory bound for long drives).
  void DropBefore(double s);
  std::size_t NumSegments() const { return segments_.size(); }

 private:
  struct Segment {
    double s0 = 0, length = 0, curvature = 0;
    PathPoint start;
  };
  void Extend();
  void Push(double length, double curvature);
  static PathPoint Evaluate(const Segment& segment, double ds);

  PathShape shape_;
  Rng rng_;
  double initial_heading_;
  double turn_radius_;
  std::deque<Segment> segments_;
  int pattern_step_ = 0;
};

}  // namespace edgecarve::sim
