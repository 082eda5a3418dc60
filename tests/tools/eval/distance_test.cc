#include "tools/eval/distance.h"

#include <gtest/gtest.h>

#include <random>

#include "tests/tools/eval/test_meshes.h"

namespace edgecarve::eval {
namespace {

Eigen::Vector3d RandomPoint(std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  return {u(rng), u(rng), u(rng)};
}

// Distance to a triangle by dense barycentric sampling: an upper bound that
// converges to the true distance.
double SampledDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                       const Eigen::Vector3d& c) {
  constexpr int kSteps = 300;
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= kSteps; ++i) {
    for (int j = 0; i + j <= kSteps; ++j) {
      const double s = static_cast<double>(i) / kSteps;
      const double t = static_cast<double>(j) / kSteps;
      best = std::min(best, (a + s * (b - a) + t * (c - a) - p).norm());
    }
  }
  return best;
}

TEST(Distance, ClosestPointOnTriangleMatchesDenseSampling) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d a = RandomPoint(rng, 1.0);
    const Eigen::Vector3d b = RandomPoint(rng, 1.0);
    const Eigen::Vector3d c = RandomPoint(rng, 1.0);
    const Eigen::Vector3d p = RandomPoint(rng, 2.0);
    const Eigen::Vector3d q = ClosestPointOnTriangle(p, a, b, c);
    const double exact = (q - p).norm();
    const double sampled = SampledDistance(p, a, b, c);
    // The sampled value can only be larger; the lattice spacing bounds how much.
    EXPECT_LE(exact, sampled + 1e-12);
    EXPECT_NEAR(exact, sampled, 0.02) << "trial " << trial;
  }
}

TEST(Distance, KnownCasesAndDegenerateTriangles) {
  const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  EXPECT_NEAR(
      (ClosestPointOnTriangle({0.2, 0.2, 3}, a, b, c) - Eigen::Vector3d(0.2, 0.2, 0)).norm(), 0.0,
      1e-15);
  EXPECT_EQ(ClosestPointOnTriangle({-1, -1, 0}, a, b, c), a);
  EXPECT_NEAR((ClosestPointOnTriangle({1, 1, 0}, a, b, c) - Eigen::Vector3d(0.5, 0.5, 0)).norm(),
              0.0, 1e-15);
  // Collinear corners: the nearest point of the segment.
  const Eigen::Vector3d q = ClosestPointOnTriangle({0.5, 1, 0}, a, b, Eigen::Vector3d(2, 0, 0));
  EXPECT_NEAR((q - Eigen::Vector3d(0.5, 0, 0)).norm(), 0.0, 1e-15);
  // All corners equal.
  EXPECT_EQ(ClosestPointOnTriangle({3, 4, 0}, b, b, b), b);
}

TEST(Distance, TreeQueriesMatchBruteForce) {
  std::mt19937 rng(11);
  TriangleMesh mesh;
  for (int t = 0; t < 500; ++t) {
    const Eigen::Vector3d centre = RandomPoint(rng, 20.0);
    for (int k = 0; k < 3; ++k) mesh.vertices.push_back(centre + RandomPoint(rng, 1.0));
    const auto base = static_cast<std::uint32_t>(3 * t);
    mesh.triangles.push_back({base, base + 1, base + 2});
  }
  const TriangleDistance to_mesh(mesh);
  const PointDistance to_points(mesh.vertices);
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::Vector3d p = RandomPoint(rng, 25.0);
    double best = std::numeric_limits<double>::infinity();
    for (const auto& t : mesh.triangles) {
      const auto& v = mesh.vertices;
      best = std::min(best, (ClosestPointOnTriangle(p, v[t[0]], v[t[1]], v[t[2]]) - p).norm());
    }
    double best_point = std::numeric_limits<double>::infinity();
    for (const auto& v : mesh.vertices) best_point = std::min(best_point, (v - p).norm());
    const NearestResult r = to_mesh.Nearest(p);
    EXPECT_DOUBLE_EQ(r.distance, best);
    EXPECT_NEAR((r.closest - p).norm(), best, 1e-12);
    EXPECT_DOUBLE_EQ(to_points.Nearest(p).distance, best_point);
    // A search bound below the answer finds nothing.
    EXPECT_TRUE(std::isinf(to_mesh.Nearest(p, best * 0.5).distance));
  }
}

TEST(Distance, EmptySetsAndBadIndices) {
  const TriangleMesh empty;
  const TriangleDistance to_nothing(empty);
  EXPECT_TRUE(std::isinf(to_nothing.Nearest({0, 0, 0}).distance));
  TriangleMesh bad = testing::Square(0, 1, 0, 1, 0, 1);
  bad.triangles.push_back({0, 1, 99});
  EXPECT_THROW(TriangleDistance{bad}, std::invalid_argument);
}

TEST(Distance, ManyCoincidentPointsStillWork) {
  std::vector<Eigen::Vector3d> points(1000, Eigen::Vector3d(1, 2, 3));
  points.emplace_back(5, 5, 5);
  const PointDistance tree(points);
  EXPECT_DOUBLE_EQ(tree.Nearest({5, 5, 6}).distance, 1.0);
  EXPECT_DOUBLE_EQ(tree.Nearest({1, 2, 4}).distance, 1.0);
}

}  // namespace
}  // namespace edgecarve::eval
