// Streams the static scene along the path in tiles of fixed arc length.
//
// Tiles must be generated in increasing index order: the building, parked
// car and street furniture cursors carry over from one tile to the next, so
// objects never straddle a seam twice and a drive of any length is
// reproduced exactly from the seed. Memory is the caller's: it keeps the
// tiles it needs and drops the others.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <deque>

#include "tools/sim/path.h"
#include "tools/sim/scene.h"

namespace edgecarve::sim {

struct SceneTile {
  int index = 0;
  double s_begin = 0.0, s_end = 0.0;  // path arc length covered, m
  SceneMesh mesh;                     // world frame
};

class TileGenerator {
 public:
  // road_z: height of the road surface in the world frame.
  TileGenerator(Path* path, std::uint64_t seed, double tile_length_m, double road_z,
                int first_index);

  // Generates the next tile (first_index, first_index + 1, ...).
  void Next(SceneTile* tile);
  double TileLength() const { return tile_length_; }

 private:
  using Footprint = std::array<Eigen::Vector2d, 4>;
  struct Side {
    double sign = 1.0;  // +1 left of the path, -1 right
    double next_building_s = 0, next_car_s = 0, next_furniture_s = 0;
    std::deque<Footprint> recent;  // last footprints, to keep buildings apart on inner bends
  };

  void AddStrips(double s0, double s1, SceneMesh* mesh, Rng& rng);
  void AddBuildings(Side* side, double s1, SceneMesh* mesh, Rng& rng);
  void AddParkedCars(Side* side, double s1, SceneMesh* mesh, Rng& rng);
  void AddFurniture(Side* side, double s1, SceneMesh* mesh, Rng& rng);
  // Smallest distance from the footprint's outline to the path near s.
  double ClearanceToPath(const Footprint& footprint, double s);
  // Smallest distance from the footprint's outline to the centre lines of
  // the junctions' cross streets near s.
  double ClearanceToCrossStreets(const Footprint& footprint, double s);
  void AddCrossStreetBuildings(const Junction& junction, double arm_length, SceneMesh* mesh,
                               Rng& rng);

  Path* path_;
  std::uint64_t seed_;
  double tile_length_;
  double road_z_;
  int next_index_;
  std::array<Side, 2> sides_;
};

}  // namespace edgecarve::sim
