// Area-weighted, deterministic samples of a triangle surface.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <vector>

#include "core/mesh/triangle_mesh.h"

namespace edgecarve::eval {

struct SurfaceSamples {
  std::vector<Eigen::Vector3d> points;
  std::vector<std::uint32_t> triangles;  // the triangle each sample lies on
  double area_m2 = 0.0;                  // total surface area
  double area_per_sample_m2 = 0.0;
  std::size_t drawn = 0;  // samples drawn, before any later filtering
};

double SurfaceArea(const TriangleMesh& mesh);

// About area * samples_per_m2 samples (at most max_samples, at least one
// per nonzero surface), stratified along the cumulative area so every
// triangle gets its share, positions inside triangles from a fixed-seed
// generator. The mesh's indices must be valid.
// With `only` given, samples just those triangles (indices into mesh);
// area_m2 is then their area.
SurfaceSamples SampleSurface(const TriangleMesh& mesh, double samples_per_m2,
                             std::size_t max_samples, std::uint64_t seed,
                             const std::vector<std::uint32_t>* only = nullptr);

// Triangles with a point within `radius_m` of some centre (by bounding
// box, so a few more): what cameras with that range can see at all.
std::vector<std::uint32_t> TrianglesNear(const TriangleMesh& mesh,
                                         const std::vector<Eigen::Vector3d>& centres,
                                         double radius_m);

}  // namespace edgecarve::eval
