// Thousands of small randomised incremental updates with retirement; after
// every update the brute-force invariants and the independent topology
// checker must agree with the incremental state.
#include <gtest/gtest.h>

#include <random>

#include "core/carving/carver.h"
#include "core/mesh/mesh_topology.h"
#include "tests/core/carving/carver_test_support.h"

namespace edgecarve {
namespace {

CarverOptions TinyOptions(bool exclude_steiner) {
  CarverOptions o;
  o.max_ray_length_m = 6.0;
  o.steiner_step_m = 2.5;
  o.steiner_radius_m = 8.5;
  o.retire_distance_m = 11.5;
  o.retire_bucket_m = 3.0;
  o.exclude_steiner_triangles = exclude_steiner;
  return o;
}

// A corridor along +x: floor z = 0, walls y = +-3, random clutter and
// points floating in already carved space; cameras jitter around the axis.
class RandomWorld {
 public:
  explicit RandomWorld(std::uint32_t seed) : rng_(seed) {}

  MapUpdate Next() {
    MapUpdate u;
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    MapCamera cam;
    cam.id = frame_;
    x_ += 0.3 + 0.5 * unit(rng_);
    cam.world_from_camera = Rigid3d::Identity();
    cam.world_from_camera.translation() =
        Eigen::Vector3d(x_, unit(rng_) - 0.5, 1.0 + 0.5 * unit(rng_));
    u.cameras.push_back(cam);
    const int n = 2 + static_cast<int>(unit(rng_) * 7);
    for (int k = 0; k < n; ++k) {
      MapPoint p;
      p.id = next_id_++;
      const double px = x_ + 0.5 + unit(rng_) * 4.5;
      const double kind = unit(rng_);
      if (kind < 0.3) {
        p.point_in_world = {px, -3.0 + 6.0 * unit(rng_), 0.02 * unit(rng_)};
      } else if (kind < 0.8) {
        p.point_in_world = {px, unit(rng_) < 0.5 ? -3.0 : 3.0, 3.0 * unit(rng_)};
      } else {
        // Anywhere in the corridor, often inside carved space.
        p.point_in_world = {x_ - 1.0 + unit(rng_) * 4.0, -2.5 + 5.0 * unit(rng_),
                            0.2 + 2.5 * unit(rng_)};
      }
      const int views = 1 + static_cast<int>(unit(rng_) * 5);
      for (int v = views; v >= 0; --v) {
        if (frame_ >= static_cast<std::uint64_t>(v)) p.seen_by.push_back(frame_ - v);
      }
      u.points.push_back(std::move(p));
    }
    ++frame_;
    return u;
  }

 private:
  std::mt19937 rng_;
  std::uint64_t frame_ = 0;
  PointId next_id_ = 1;
  double x_ = 0.0;
};

void RunRandomDrive(bool exclude_steiner, int updates, std::uint32_t seed, bool moving = false) {
  InMemorySurfaceSink sink;
  CarverOptions options = TinyOptions(exclude_steiner);
  options.moving_removal_enabled = moving;
  Carver carver(options, &sink);
  RandomWorld world(seed);
  for (int k = 0; k < updates; ++k) {
    const CarverStats s = carver.Update(world.Next());
    ASSERT_EQ(s.walk_failures, 0U) << "update " << k;
    // The carving invariant: every live camera centre lies in carved space.
    ASSERT_EQ(s.cameras_outside_o, 0U) << "update " << k;
    ASSERT_EQ(carver.CheckInvariants(), "") << "update " << k;
    TriangleMesh live;
    carver.ExtractLiveMesh(&live);
    const TopologyReport topo = AnalyzeTopology(live);
    ASSERT_TRUE(topo.IsOrientedManifold()) << "update " << k << ": " << topo.Summary();
    if (!exclude_steiner && k % 25 == 0) {
      // Frozen chunks + live surface = the whole boundary of O: closed.
      std::vector<const TriangleMesh*> parts;
      for (const TriangleMesh& c : sink.chunks()) parts.push_back(&c);
      parts.push_back(&live);
      const TopologyReport all = AnalyzeTopology(testing::MergeMeshes(parts));
      ASSERT_TRUE(all.IsOrientedManifold()) << "update " << k << ": " << all.Summary();
      ASSERT_EQ(all.boundary_edges, 0U) << "update " << k << ": " << all.Summary();
    }
  }
  const CarverStats t = carver.Totals();
  EXPECT_GT(t.cells_retired, 1000U);
  EXPECT_GT(t.vertices_removed, 100U);
  EXPECT_GT(t.points_deferred + t.cells_removed_from_o, 0U);
  EXPECT_GT(sink.chunks().size(), 10U);
  if (moving) {
    EXPECT_GT(t.points_removed_moving, 10U);
  }
  // Bounded: the live triangulation does not grow with the distance driven.
  EXPECT_LT(t.vertices, 3000U);
  carver.RetireAll();
  TriangleMesh live;
  carver.ExtractLiveMesh(&live);
  EXPECT_TRUE(live.triangles.empty());
  if (!exclude_steiner) {
    std::vector<const TriangleMesh*> parts;
    for (const TriangleMesh& c : sink.chunks()) parts.push_back(&c);
    const TopologyReport all = AnalyzeTopology(testing::MergeMeshes(parts));
    EXPECT_TRUE(all.IsOrientedManifold()) << all.Summary();
    EXPECT_EQ(all.boundary_edges, 0U) << all.Summary();
  }
}

TEST(CarverRandom, ThousandsOfUpdatesKeepAllInvariantsWithSteinerSurface) {
  RunRandomDrive(false, 1500, 11);
}

TEST(CarverRandom, ThousandsOfUpdatesKeepAllInvariantsDefaultOutput) {
  RunRandomDrive(true, 1500, 12);
}

// Moving-point removal on (points floating in carved space are removed
// while the vehicle's body box passes them, and when seen past).
TEST(CarverRandom, ThousandsOfUpdatesWithMovingPointRemoval) {
  RunRandomDrive(false, 1500, 13, true);
}

}  // namespace
}  // namespace edgecarve
