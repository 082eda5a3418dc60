#include "tools/eval/sampling.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <random>

namespace edgecarve::eval {
namespace {

double TriangleArea(const TriangleMesh& mesh, const std::array<std::uint32_t, 3>& t) {
  const Eigen::Vector3d& a = mesh.vertices[t[0]];
  return 0.5 * (mesh.vertices[t[1]] - a).cross(mesh.vertices[t[2]] - a).norm();
}

// Uniform in [0, 1) from 53 random bits: the same on every standard library,
// unlike std::uniform_real_distribution.
double Unit(std::mt19937_64& generator) {
  return static_cast<double>(generator() >> 11) * 0x1.0p-53;
}

}  // namespace

double SurfaceArea(const TriangleMesh& mesh) {
  double area = 0.0;
  for (const auto& t : mesh.triangles) area += TriangleArea(mesh, t);
  return area;
}

std::vector<std::uint32_t> TrianglesNear(const TriangleMesh& mesh,
                                         const std::vector<Eigen::Vector3d>& centres,
                                         double radius_m) {
  std::vector<std::uint32_t> near;
  const double radius2 = radius_m * radius_m;
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    Eigen::AlignedBox3d box;
    for (const std::uint32_t v : mesh.triangles[i]) box.extend(mesh.vertices[v]);
    for (const Eigen::Vector3d& c : centres) {
      if (box.squaredExteriorDistance(c) <= radius2) {
        near.push_back(static_cast<std::uint32_t>(i));
        break;
      }
    }
  }
  return near;
}

SurfaceSamples SampleSurface(const TriangleMesh& mesh, double samples_per_m2,
                             std::size_t max_samples, std::uint64_t seed,
                             const std::vector<std::uint32_t>* only) {
  SurfaceSamples samples;
  std::vector<std::uint32_t> all;
  if (only == nullptr) {
    all.resize(mesh.triangles.size());
    for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<std::uint32_t>(i);
    only = &all;
  }
  const std::vector<std::uint32_t>& subset = *only;
  std::vector<double> cumulative(subset.size());
  double total = 0.0;
  for (std::size_t i = 0; i < subset.size(); ++i) {
    total += TriangleArea(mesh, mesh.triangles[subset[i]]);
    cumulative[i] = total;
  }
  samples.area_m2 = total;
  if (!(total > 0.0) || max_samples == 0) return samples;
  const double wanted = std::ceil(total * samples_per_m2);
  const auto count =
      static_cast<std::size_t>(std::clamp(wanted, 1.0, static_cast<double>(max_samples)));
  samples.area_per_sample_m2 = total / static_cast<double>(count);
  samples.drawn = count;
  samples.points.reserve(count);
  samples.triangles.reserve(count);
  std::mt19937_64 generator(seed);
  for (std::size_t k = 0; k < count; ++k) {
    // Stratified: sample k falls in the k-th equal slice of the total area.
    const double u = (static_cast<double>(k) + Unit(generator)) * samples.area_per_sample_m2;
    const auto it = std::upper_bound(cumulative.begin(), cumulative.end(), u);
    const std::uint32_t t =
        subset[std::min<std::size_t>(it - cumulative.begin(), cumulative.size() - 1)];
    const auto& tri = mesh.triangles[t];
    // Uniform point in the triangle: fold the unit square onto it.
    double r1 = Unit(generator);
    double r2 = Unit(generator);
    if (r1 + r2 > 1.0) {
      r1 = 1.0 - r1;
      r2 = 1.0 - r2;
    }
    const Eigen::Vector3d& a = mesh.vertices[tri[0]];
    samples.points.push_back(a + r1 * (mesh.vertices[tri[1]] - a) +
                             r2 * (mesh.vertices[tri[2]] - a));
    samples.triangles.push_back(t);
  }
  return samples;
}

}  // namespace edgecarve::eval
