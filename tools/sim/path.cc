#include "tools/sim/path.h"

#include <cmath>

namespace edgecarve::sim {
namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
}  // namespace

Path::Path(PathShape shape, std::uint64_t seed, double initial_heading_rad, double turn_radius_m)
    : shape_(shape),
      rng_(HashCombine(seed, 0x9a7b)),
      initial_heading_(initial_heading_rad),
      turn_radius_(turn_radius_m) {
  Extend();
}

void Path::Push(double length, double curvature) {
  Segment segment;
  if (segments_.empty()) {
    segment.s0 = 0.0;
    segment.start.heading = initial_heading_;
  } else {
    const Segment& last = segments_.back();
    segment.s0 = last.s0 + last.length;
    segment.start = Evaluate(last, last.length);
  }
  segment.length = length;
  segment.curvature = curvature;
  segment.start.curvature = curvature;
  segments_.push_back(segment);
}

void Path::Extend() {
  const double heading_now = segments_.empty()
                                 ? initial_heading_
                                 : Evaluate(segments_.back(), segments_.back().length).heading;
  switch (shape_) {
    case PathShape::kStraight:
      Push(1000.0, 0.0);
      break;
    case PathShape::kCurves: {
      // Gentle bends that steer back toward the initial heading, so the
      // drive wanders but never loops.
      Push(rng_.Uniform(40.0, 110.0), 0.0);
      const double deviation = std::remainder(heading_now - initial_heading_, 2.0 * kPi);
      double sign = rng_.Bernoulli(0.5) ? 1.0 : -1.0;
      if (std::abs(deviation) > 20.0 * kDeg) sign = deviation > 0 ? -1.0 : 1.0;
      const double radius = rng_.Uniform(150.0, 350.0);
      const double angle = rng_.Uniform(10.0, 25.0) * kDeg;
      Push(radius * angle, sign / radius);
      break;
    }
    case PathShape::kSBends: {
      const double sign = (pattern_step_ % 2 == 0) ? 1.0 : -1.0;
      const double radius = rng_.Uniform(60.0, 90.0);
      const double angle = rng_.Uniform(20.0, 30.0) * kDeg;
      Push(rng_.Uniform(25.0, 40.0), 0.0);
      Push(radius * angle, sign / radius);
      Push(radius * angle, -sign / radius);
      break;
    }
    case PathShape::kJunctionTurns: {
      // Left and right turns alternate: a staircase through the city grid.
      const double sign = (pattern_step_ % 2 == 0) ? 1.0 : -1.0;
      Push(pattern_step_ == 0 ? 40.0 : rng_.Uniform(90.0, 140.0), 0.0);
      Push(turn_radius_ * kPi / 2.0, sign / turn_radius_);
      break;
    }
  }
  ++pattern_step_;
}

PathPoint Path::Evaluate(const Segment& segment, double ds) {
  PathPoint p;
  const double h0 = segment.start.heading;
  const double k = segment.curvature;
  p.curvature = k;
  if (std::abs(k) < 1e-12) {
    p.heading = h0;
    p.position = segment.start.position + ds * Eigen::Vector2d(std::cos(h0), std::sin(h0));
  } else {
    p.heading = h0 + k * ds;
    p.position =
        segment.start.position + Eigen::Vector2d((std::sin(p.heading) - std::sin(h0)) / k,
                                                 -(std::cos(p.heading) - std::cos(h0)) / k);
  }
  return p;
}

PathPoint Path::At(double s) {
  while (segments_.back().s0 + segments_.back().length <= s) Extend();
  if (s < segments_.front().s0) {
    PathPoint p = segments_.front().start;
    p.position += (s - segments_.front().s0) * p.Tangent();
    p.curvature = 0.0;
    return p;
  }
  // Segments are few and queries local: scan from the back.
  for (auto it = segments_.rbegin(); it != segments_.rend(); ++it) {
    if (s >= it->s0) return Evaluate(*it, s - it->s0);
  }
  return Evaluate(segments_.front(), s - segments_.front().s0);
}

void Path::BoundariesBetween(double s0, double s1, std::vector<double>* out) {
  At(s1);
  for (const Segment& segment : segments_) {
    if (segment.s0 > s0 && segment.s0 < s1) out->push_back(segment.s0);
  }
}

void Path::JunctionsBetween(double s0, double s1, std::vector<Junction>* out) {
  if (shape_ != PathShape::kJunctionTurns) return;
  At(s1);
  for (const Segment& segment : segments_) {
    if (std::abs(segment.curvature) < 1e-12) continue;
    const double end = segment.s0 + segment.length;
    if (end < s0 || segment.s0 > s1) continue;
    Junction j;
    j.s_start = segment.s0;
    j.s_end = end;
    j.arc_start = segment.start.position;
    const PathPoint last = Evaluate(segment, segment.length);
    j.arc_end = last.position;
    j.t_in = segment.start.Tangent();
    j.t_out = last.Tangent();
    j.turn_sign = segment.curvature > 0 ? 1.0 : -1.0;
    out->push_back(j);
  }
}

bool Path::IsJunctionTurn(double s) {
  return shape_ == PathShape::kJunctionTurns && std::abs(At(s).curvature) > 1e-12;
}

void Path::DropBefore(double s) {
  while (segments_.size() > 1 && segments_[1].s0 < s &&
         segments_.front().s0 + segments_.front().length < s) {
    segments_.pop_front();
  }
}

}  // namespace edgecarve::sim
