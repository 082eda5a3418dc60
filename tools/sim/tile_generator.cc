#include "tools/sim/tile_generator.h"

#include <algorithm>
#include <cmath>

#include "tools/sim/materials.h"
#include "tools/sim/objects.h"

namespace edgecarve::sim {
namespace {

using R = RoadLayout;
constexpr double kSidewalkOuter = R::kKerbWidth + R::kSidewalkWidth;  // beyond the kerb line
constexpr double kGroundWidth = 30.0;  // ground strip behind the sidewalk, m
constexpr double kArcStep = 2.0;       // strip sampling on bends, m
// On straights too, so that the lidar's BVH is not made of 50 m slivers.
constexpr double kStraightStep = 5.0;  // m
constexpr double kArmBeyond = 30.0;    // cross street length beyond the junction, m
constexpr double kArmDrop = 0.002;     // cross streets sit this much below the main road, m
constexpr double kArmGroundWidth =
    18.0;                               // ground beside a cross street, beyond a sidewalk width, m
constexpr double kArmClearance = 11.0;  // buildings and furniture keep off cross streets, m

Eigen::Vector3d Lift(const Eigen::Vector2d& p, double z) { return {p.x(), p.y(), z}; }

// Separating-axis test of two convex quads.
bool Overlap(const std::array<Eigen::Vector2d, 4>& a, const std::array<Eigen::Vector2d, 4>& b) {
  for (const auto* poly : {&a, &b}) {
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector2d e = (*poly)[(i + 1) % 4] - (*poly)[i];
      const Eigen::Vector2d n(-e.y(), e.x());
      double amin = 1e300, amax = -1e300, bmin = 1e300, bmax = -1e300;
      for (int k = 0; k < 4; ++k) {
        amin = std::min(amin, n.dot(a[k]));
        amax = std::max(amax, n.dot(a[k]));
        bmin = std::min(bmin, n.dot(b[k]));
        bmax = std::max(bmax, n.dot(b[k]));
      }
      const double slack = 0.05 * n.norm();
      if (amax <= bmin + slack || bmax <= amin + slack) return false;
    }
  }
  return true;
}

}  // namespace

TileGenerator::TileGenerator(Path* path, std::uint64_t seed, double tile_length_m, double road_z,
                             int first_index)
    : path_(path),
      seed_(seed),
      tile_length_(tile_length_m),
      road_z_(road_z),
      next_index_(first_index) {
  const double s0 = first_index * tile_length_m;
  sides_[0].sign = -1.0;
  sides_[1].sign = 1.0;
  for (Side& side : sides_) {
    side.next_building_s = side.next_car_s = side.next_furniture_s = s0;
  }
}

void TileGenerator::Next(SceneTile* tile) {
  tile->index = next_index_++;
  tile->s_begin = tile->index * tile_length_;
  tile->s_end = tile->s_begin + tile_length_;
  tile->mesh.Clear();
  Rng rng(HashCombine(seed_, static_cast<std::uint64_t>(tile->index) + 0x51u));
  AddStrips(tile->s_begin, tile->s_end, &tile->mesh, rng);
  for (Side& side : sides_) {
    AddBuildings(&side, tile->s_end, &tile->mesh, rng);
    AddParkedCars(&side, tile->s_end, &tile->mesh, rng);
    AddFurniture(&side, tile->s_end, &tile->mesh, rng);
  }
}

void TileGenerator::AddStrips(double s0, double s1, SceneMesh* mesh, Rng& rng) {
  std::vector<double> cuts = {s0};
  path_->BoundariesBetween(s0, s1, &cuts);
  cuts.push_back(s1);
  std::vector<double> samples;
  for (std::size_t i = 0; i + 1 < cuts.size(); ++i) {
    const double a = cuts[i], b = cuts[i + 1];
    const bool bend = std::abs(path_->At(0.5 * (a + b)).curvature) > 1e-9;
    const double step = bend ? kArcStep : kStraightStep;
    const int steps = std::max(1, static_cast<int>(std::ceil((b - a) / step)));
    for (int k = 0; k < steps; ++k) samples.push_back(a + (b - a) * k / steps);
  }
  samples.push_back(s1);
  std::vector<PathPoint> points;
  for (const double s : samples) points.push_back(path_->At(s));

  auto material = [&](Pattern pattern, float albedo, float noise, float scale, float reflectance) {
    Material m;
    m.pattern = pattern;
    m.albedo = albedo;
    m.noise_amplitude = noise;
    m.noise_scale_m = scale;
    m.reflectance = reflectance;
    m.seed = static_cast<std::uint32_t>(HashCombine(seed_, static_cast<std::uint64_t>(pattern)));
    m.param[0] = 0.5f;  // paving slab size
    return mesh->AddMaterial(m);
  };
  const std::uint32_t road = material(Pattern::kRoad, 0.2f, 0.35f, 0.06f, 0.12f);
  const std::uint32_t kerb = material(Pattern::kPlain, 0.62f, 0.1f, 0.05f, 0.4f);
  const std::uint32_t paving = material(Pattern::kPaving, 0.5f, 0.15f, 0.07f, 0.3f);
  const std::uint32_t ground = material(Pattern::kPlain, 0.3f, 0.3f, 0.4f, 0.2f);

  const double zr = road_z_;
  const double zs = road_z_ + R::kKerbHeight;
  // Cross-section profile (d0, z0) -> (d1, z1); the face normal is the
  // profile direction turned by +90 degrees in the (d, z) plane.
  auto strip = [&](double d0, double z0, double d1, double z1, std::uint32_t m) {
    mesh->BeginPart();
    const double len = std::hypot(d1 - d0, z1 - z0);
    const bool horizontal = std::abs(z1 - z0) < 1e-9;
    const double side = d0 + d1 < R::kRightKerb + R::kLeftKerb - 1e-9 ? -1.0 : 1.0;
    const bool road_strip = d0 < R::kRightKerb + 1e-9 && d1 > R::kLeftKerb - 1e-9;
    for (std::size_t i = 0; i + 1 < points.size(); ++i) {
      // The outer corner of a junction turn opens onto the cross street.
      const double mid = 0.5 * (samples[i] + samples[i + 1]);
      if (!road_strip && path_->IsJunctionTurn(mid) && side * path_->At(mid).curvature < 0.0) {
        continue;
      }
      // Inner side of a bend: stop short of the centre of curvature.
      auto clamp = [](const PathPoint& p, double d) {
        if (std::abs(p.curvature) < 1e-9 || d * p.curvature <= 0.0) return d;
        const double limit = 0.85 / std::abs(p.curvature);
        return std::clamp(d, -limit, limit);
      };
      const PathPoint& p = points[i];
      const PathPoint& q = points[i + 1];
      const double sa = samples[i], sb = samples[i + 1];
      const double pd0 = clamp(p, d0), pd1 = clamp(p, d1), qd0 = clamp(q, d0), qd1 = clamp(q, d1);
      const double v0 = horizontal ? d0 : 0.0;
      const double v1 = horizontal ? d1 : len;
      mesh->AddQuad(
          Lift(p.Offset(pd0), z0), Lift(q.Offset(qd0), z0), Lift(q.Offset(qd1), z1),
          Lift(p.Offset(pd1), z1),
          {Eigen::Vector2d(sa, horizontal ? pd0 : v0), Eigen::Vector2d(sb, horizontal ? qd0 : v0),
           Eigen::Vector2d(sb, horizontal ? qd1 : v1), Eigen::Vector2d(sa, horizontal ? pd1 : v1)},
          m);
    }
    mesh->EndPart();
  };
  strip(R::kRightKerb, zr, R::kLeftKerb, zr, road);
  // Right side (negative d): kerb face toward +d, kerb top, sidewalk, ground.
  const double rk = R::kRightKerb;
  strip(rk, zs, rk, zr, kerb);
  strip(rk - R::kKerbWidth, zs, rk, zs, kerb);
  strip(rk - kSidewalkOuter, zs, rk - R::kKerbWidth, zs, paving);
  strip(rk - kSidewalkOuter - kGroundWidth, zs, rk - kSidewalkOuter, zs, ground);
  const double lk = R::kLeftKerb;
  strip(lk, zr, lk, zs, kerb);
  strip(lk, zs, lk + R::kKerbWidth, zs, kerb);
  strip(lk + R::kKerbWidth, zs, lk + kSidewalkOuter, zs, paving);
  strip(lk + kSidewalkOuter, zs, lk + kSidewalkOuter + kGroundWidth, zs, ground);

  // Cross streets of the junction turns whose arcs start in this tile: the
  // incoming road straight on and the outgoing road backwards, just below
  // the main strip (which wins where they overlap), over ground strips.
  std::vector<Junction> junctions;
  path_->JunctionsBetween(s0, s1, &junctions);
  for (const Junction& j : junctions) {
    if (j.s_start < s0 || j.s_start >= s1) continue;
    const double length = (j.s_end - j.s_start) * 2.0 / 3.14159265358979323846 + kArmBeyond;
    mesh->BeginPart();
    auto arm = [&](const Eigen::Vector2d& origin, const Eigen::Vector2d& f, double u0,
                   double u_sign, double v_sign, double z, bool is_ground) {
      const Eigen::Vector2d n(-f.y(), f.x());
      // Lateral extent in the arm's own left normal n.
      const double margin = is_ground ? kSidewalkOuter + kArmGroundWidth : 0.0;
      const double a0 = (v_sign > 0 ? R::kRightKerb : -R::kLeftKerb) - margin;
      const double a1 = (v_sign > 0 ? R::kLeftKerb : -R::kRightKerb) + margin;
      const std::uint32_t surface = is_ground ? ground : road;
      const int steps = static_cast<int>(std::ceil(length / kStraightStep));
      for (int k = 0; k < steps; ++k) {
        const double l0 = length * k / steps, l1 = length * (k + 1) / steps;
        auto at = [&](double l, double d) { return Lift(origin + l * f + d * n, z); };
        auto uv = [&](double l, double d) { return Eigen::Vector2d(u0 + u_sign * l, v_sign * d); };
        mesh->AddQuad(at(l0, a0), at(l1, a0), at(l1, a1), at(l0, a1),
                      {uv(l0, a0), uv(l1, a0), uv(l1, a1), uv(l0, a1)}, surface);
      }
    };
    arm(j.arc_start, j.t_in, j.s_start, 1.0, 1.0, zr - kArmDrop, false);
    arm(j.arc_end, -j.t_out, j.s_end, -1.0, -1.0, zr - kArmDrop, false);
    mesh->EndPart();
    // Ground along the cross streets, under their buildings.
    mesh->BeginPart();
    arm(j.arc_start, j.t_in, j.s_start, 1.0, 1.0, zr - 2.0 * kArmDrop, true);
    arm(j.arc_end, -j.t_out, j.s_end, -1.0, -1.0, zr - 2.0 * kArmDrop, true);
    mesh->EndPart();
    AddCrossStreetBuildings(j, length, mesh, rng);
  }
}

void TileGenerator::AddCrossStreetBuildings(const Junction& j, double length, SceneMesh* mesh,
                                            Rng& rng) {
  const std::pair<Eigen::Vector2d, Eigen::Vector2d> arms[2] = {
      {j.arc_start, j.t_in}, {j.arc_end, Eigen::Vector2d(-j.t_out)}};
  std::vector<Footprint> placed;
  for (int a = 0; a < 2; ++a) {
    const Eigen::Vector2d origin = arms[a].first, f = arms[a].second;
    const Eigen::Vector2d n(-f.y(), f.x());
    const Eigen::Vector2d& other_origin = arms[1 - a].first;
    const Eigen::Vector2d& other_f = arms[1 - a].second;
    for (const double sign : {-1.0, 1.0}) {
      // The arm's road spans [kRightKerb, kLeftKerb] along n for arm 0 and
      // the mirror for arm 1; buildings stand a sidewalk's width beyond.
      const double road_edge = (a == 0) == (sign > 0) ? R::kLeftKerb : -R::kRightKerb;
      double along = 0.0;
      while (along < length) {
        BuildingShape shape;
        shape.width = rng.Uniform(8.0, 20.0);
        shape.depth = rng.Uniform(8.0, 14.0);
        shape.floors = rng.UniformInt(2, 6);
        shape.ground_floor = rng.Uniform(3.6, 4.4);
        shape.floor = rng.Uniform(2.9, 3.4);
        shape.parapet = rng.Uniform(0.3, 0.9);
        const double gap = rng.Bernoulli(0.3) ? rng.Uniform(2.0, 6.0) : 0.0;
        const std::uint64_t building_seed = rng.Next();
        const double mid = along + 0.5 * shape.width;
        along += shape.width + gap;
        // Right-handed frame, y away from the arm.
        const Eigen::Vector2d ex2 = sign > 0 ? f : Eigen::Vector2d(-f);
        const Eigen::Vector2d ey2 = sign * n;
        const Eigen::Vector2d facade_mid = origin + mid * f + (road_edge + kSidewalkOuter) * ey2;
        const Eigen::Vector2d corner2 = facade_mid - 0.5 * shape.width * ex2;
        const Footprint footprint = {corner2, corner2 + shape.width * ex2,
                                     corner2 + shape.width * ex2 + shape.depth * ey2,
                                     corner2 + shape.depth * ey2};
        if (ClearanceToPath(footprint, j.s_start) < R::kLeftKerb + kSidewalkOuter - 0.3) continue;
        double other = 1e300;
        for (const Eigen::Vector2d& p : footprint) {
          const double l = std::clamp((p - other_origin).dot(other_f), 0.0, length);
          other = std::min(other, (p - (other_origin + l * other_f)).norm());
        }
        if (other < kArmClearance) continue;
        bool collides = false;
        for (const Footprint& q : placed) collides = collides || Overlap(footprint, q);
        if (collides) continue;
        placed.push_back(footprint);
        Eigen::Matrix3d axes;
        axes.col(0) = Lift(ex2, 0.0);
        axes.col(1) = Lift(ey2, 0.0);
        axes.col(2) = Eigen::Vector3d::UnitZ();
        Rng building_rng(building_seed);
        // On the junction's ground square, not on a sidewalk.
        AddBuilding(mesh, Lift(corner2, road_z_ - 2.0 * kArmDrop), axes, shape, building_rng);
      }
    }
  }
}

double TileGenerator::ClearanceToCrossStreets(const Footprint& footprint, double s) {
  std::vector<Junction> junctions;
  path_->JunctionsBetween(s - 150.0, s + 150.0, &junctions);
  double best = 1e300;
  for (const Junction& j : junctions) {
    const double length = (j.s_end - j.s_start) * 2.0 / 3.14159265358979323846 + kArmBeyond;
    for (const auto& [origin, f] :
         {std::pair{j.arc_start, j.t_in}, std::pair{j.arc_end, Eigen::Vector2d(-j.t_out)}}) {
      for (int i = 0; i < 4; ++i) {
        const Eigen::Vector2d a = footprint[i], b = footprint[(i + 1) % 4];
        for (int k = 0; k <= 10; ++k) {
          const Eigen::Vector2d p = a + (b - a) * (k / 10.0);
          const double l = std::clamp((p - origin).dot(f), 0.0, length);
          best = std::min(best, (p - (origin + l * f)).norm());
        }
      }
    }
  }
  return best;
}

double TileGenerator::ClearanceToPath(const Footprint& footprint, double s) {
  double best = 1e300;
  std::vector<Eigen::Vector2d> outline;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d a = footprint[i], b = footprint[(i + 1) % 4];
    const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 1.0)));
    for (int k = 0; k < n; ++k) outline.push_back(a + (b - a) * (static_cast<double>(k) / n));
  }
  for (double t = s - 60.0; t <= s + 60.0; t += 0.5) {
    const Eigen::Vector2d p = path_->At(t).position;
    for (const Eigen::Vector2d& o : outline) best = std::min(best, (o - p).squaredNorm());
  }
  return std::sqrt(best);
}

void TileGenerator::AddBuildings(Side* side, double s1, SceneMesh* mesh, Rng& rng) {
  const double facade_base =
      side->sign > 0 ? R::kLeftKerb + kSidewalkOuter : -(R::kRightKerb - kSidewalkOuter);
  while (side->next_building_s < s1) {
    const double width = rng.Uniform(7.0, 22.0);
    const double gap = rng.Bernoulli(0.3) ? rng.Uniform(2.0, 7.0) : 0.0;
    const double s_mid = side->next_building_s + 0.5 * width;
    side->next_building_s += width + gap;
    BuildingShape shape;
    shape.width = width;
    shape.depth = rng.Uniform(8.0, 15.0);
    shape.floors = rng.UniformInt(2, 7);
    shape.ground_floor = rng.Uniform(3.6, 4.4);
    shape.floor = rng.Uniform(2.9, 3.4);
    shape.parapet = rng.Uniform(0.3, 0.9);
    const double setback = rng.Bernoulli(0.5) ? 0.0 : rng.Uniform(0.3, 2.5);
    const double offset = facade_base + setback;  // |d| of the facade
    const std::uint64_t building_seed = rng.Next();

    const PathPoint p = path_->At(s_mid);
    const Eigen::Vector2d t = p.Tangent(), left = p.Left();
    // Right-handed local frame with y pointing away from the road.
    const Eigen::Vector2d ex2 = side->sign > 0 ? t : Eigen::Vector2d(-t);
    const Eigen::Vector2d ey2 = side->sign > 0 ? left : Eigen::Vector2d(-left);
    const Eigen::Vector2d facade_mid = p.Offset(side->sign * offset);
    const Eigen::Vector2d corner2 = facade_mid - 0.5 * width * ex2;
    const Footprint footprint = {corner2, corner2 + width * ex2,
                                 corner2 + width * ex2 + shape.depth * ey2,
                                 corner2 + shape.depth * ey2};
    if (ClearanceToPath(footprint, s_mid) < offset - 0.3) continue;
    if (ClearanceToCrossStreets(footprint, s_mid) < kArmClearance) continue;
    bool collides = false;
    for (const Footprint& other : side->recent) collides = collides || Overlap(footprint, other);
    if (collides) continue;
    side->recent.push_back(footprint);
    if (side->recent.size() > 8) side->recent.pop_front();

    Eigen::Matrix3d axes;
    axes.col(0) = Lift(ex2, 0.0);
    axes.col(1) = Lift(ey2, 0.0);
    axes.col(2) = Eigen::Vector3d::UnitZ();
    Rng building_rng(building_seed);
    AddBuilding(mesh, Lift(corner2, road_z_ + R::kKerbHeight), axes, shape, building_rng);
  }
}

void TileGenerator::AddParkedCars(Side* side, double s1, SceneMesh* mesh, Rng& rng) {
  const double d = side->sign > 0 ? 0.5 * (R::kLeftEdgeLine + R::kLeftKerb)
                                  : 0.5 * (R::kRightEdgeLine + R::kRightKerb);
  while (side->next_car_s < s1) {
    const double slot = rng.Uniform(5.5, 12.0);
    const bool parked = rng.Bernoulli(0.6);
    const std::uint64_t car_seed = rng.Next();
    const double s_mid = side->next_car_s + 0.5 * slot;
    side->next_car_s += slot;
    if (!parked) continue;
    const PathPoint p = path_->At(s_mid);
    if (std::abs(p.curvature) > 1.0 / 60.0) continue;  // no parking in tight bends
    const bool reversed = rng.Bernoulli(0.3);
    Eigen::Matrix3d axes;
    const Eigen::Vector2d t = reversed ? Eigen::Vector2d(-p.Tangent()) : p.Tangent();
    axes.col(0) = Lift(t, 0.0);
    axes.col(1) = Lift(Eigen::Vector2d(-t.y(), t.x()), 0.0);
    axes.col(2) = Eigen::Vector3d::UnitZ();
    const Eigen::Vector2d jitter = rng.Uniform(-0.15, 0.15) * p.Left();
    Rng car_rng(car_seed);
    AddCar(mesh, Lift(p.Offset(d) + jitter, road_z_), axes, car_rng);
  }
}

void TileGenerator::AddFurniture(Side* side, double s1, SceneMesh* mesh, Rng& rng) {
  const double d = side->sign > 0 ? R::kLeftKerb + 0.9 : R::kRightKerb - 0.9;
  while (side->next_furniture_s < s1) {
    const double spacing = rng.Uniform(9.0, 22.0);
    const bool tree = rng.Bernoulli(0.6);
    const std::uint64_t object_seed = rng.Next();
    const double s = side->next_furniture_s + 0.5 * spacing;
    side->next_furniture_s += spacing;
    const PathPoint p = path_->At(s);
    Rng object_rng(object_seed);
    const Eigen::Vector2d spot = p.Offset(side->sign * std::abs(d));
    const Footprint point = {spot, spot, spot, spot};
    if (ClearanceToCrossStreets(point, s) < kArmClearance - 4.0) continue;
    const Eigen::Vector3d base = Lift(spot, road_z_ + R::kKerbHeight);
    if (tree) {
      AddTree(mesh, base, object_rng);
    } else {
      AddLampPost(mesh, base, Lift(-side->sign * p.Left(), 0.0), object_rng);
    }
  }
}

}  // namespace edgecarve::sim
