// Builders of the scene's objects (buildings, cars, trees, lamp posts) in
// a local frame given by a corner or base point and right-handed axes.
#pragma once

#include <Eigen/Core>

#include "tools/sim/random.h"
#include "tools/sim/scene.h"

namespace edgecarve::sim {

struct BuildingShape {
  double width = 10, depth = 10;  // along axes.col(0), axes.col(1), m
  int floors = 3;
  double ground_floor = 4.0, floor = 3.0, parapet = 0.5;  // m
  double Height() const { return ground_floor + (floors - 1) * floor + parapet; }
};

// Building whose street facade is the face at y = 0 (normal -axes.col(1)),
// `corner` its bottom corner at x = 0; windows, door, ledges, cornice and a
// shop sign drawn from `rng`. Adds one part.
void AddBuilding(SceneMesh* mesh, const Eigen::Vector3d& corner, const Eigen::Matrix3d& axes,
                 const BuildingShape& shape, Rng& rng);

// Car centred at `base` (on the ground) with x forward, y left: a body and a
// glazed cabin (boxes) and four wheels (prisms). Adds one part.
void AddCar(SceneMesh* mesh, const Eigen::Vector3d& base, const Eigen::Matrix3d& axes, Rng& rng);

// Tree (trunk and ellipsoid crown) or lamp post with an arm reaching toward
// `toward_road` (unit, horizontal). Each adds one part.
void AddTree(SceneMesh* mesh, const Eigen::Vector3d& base, Rng& rng);
void AddLampPost(SceneMesh* mesh, const Eigen::Vector3d& base, const Eigen::Vector3d& toward_road,
                 Rng& rng);

}  // namespace edgecarve::sim
