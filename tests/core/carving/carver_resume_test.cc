// Carver::LiveInput: a new carver given the live input of another carries
// its live surface on (the daemon's restart, docs/DAEMON.md "Resume rules").
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <set>

#include "core/carving/carver.h"
#include "core/mesh/mesh_topology.h"
#include "tests/common/surface_overlap.h"
#include "tests/core/carving/carver_test_support.h"
#include "tools/synthetic_drive/synthetic_drive.h"

namespace edgecarve {
namespace {

using TriangleSet = std::set<std::array<std::array<double, 3>, 3>>;

// Triangles by their corner positions, rotated to start at the smallest
// corner (orientation kept).
TriangleSet Triangles(const TriangleMesh& mesh) {
  TriangleSet out;
  for (const auto& t : mesh.triangles) {
    std::array<std::array<double, 3>, 3> c;
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d& p = mesh.vertices[t[i]];
      c[i] = {p.x(), p.y(), p.z()};
    }
    while (!(c[0] <= c[1] && c[0] <= c[2])) std::rotate(c.begin(), c.begin() + 1, c.end());
    out.insert(c);
  }
  return out;
}

std::size_t Shared(const TriangleSet& a, const TriangleSet& b) {
  std::size_t n = 0;
  for (const auto& t : a) n += b.count(t);
  return n;
}

TEST(CarverResume, ALiveInputCarriesTheLiveSurfaceOnInANewCarver) {
  const CarverOptions options = testing::SmallCarverOptions();
  constexpr int kUpdates = 70;
  constexpr int kRestartAt = 35;
  std::vector<MapUpdate> updates;
  SyntheticDrive drive(testing::SmallDrive());
  for (int k = 0; k < kUpdates; ++k) updates.push_back(drive.Next());

  InMemorySurfaceSink whole_sink;
  Carver whole(options, &whole_sink);
  for (const MapUpdate& u : updates) whole.Update(u);

  InMemorySurfaceSink first_sink;
  Carver first(options, &first_sink);
  for (int k = 0; k < kRestartAt; ++k) first.Update(updates[k]);
  TriangleMesh first_live;
  first.ExtractLiveMesh(&first_live);
  std::uint64_t without_rays = 0;
  const MapUpdate input = first.LiveInput(&without_rays);
  EXPECT_EQ(first.CheckInvariants(), "");

  InMemorySurfaceSink second_sink;
  Carver second(options, &second_sink);
  std::uint64_t inserted = 0;
  for (const MapUpdate& u : Carver::InCameraOrder(input)) {
    const CarverStats s = second.Update(u);
    EXPECT_EQ(s.cameras_outside_o, 0U);
    inserted += s.points_inserted;
  }
  TriangleMesh second_live;
  second.ExtractLiveMesh(&second_live);
  EXPECT_TRUE(AnalyzeTopology(second_live).IsOrientedManifold());
  const TriangleSet before = Triangles(first_live);
  const TriangleSet after = Triangles(second_live);
  // Every live point comes back with its rays, the far ones included.
  EXPECT_EQ(without_rays, 0U);
  EXPECT_EQ(inserted, input.points.size());
  EXPECT_GT(input.cameras.size(), 20U);
  // The same points and rays, in the same camera order, carve the same
  // surface: measured 7,598 of 7,598 triangles (one update of everything:
  // 7,554 of 7,597).
  EXPECT_GT(Shared(before, after), before.size() * 99 / 100);
  EXPECT_NEAR(static_cast<double>(after.size()), static_cast<double>(before.size()),
              0.01 * static_cast<double>(before.size()));

  for (int k = kRestartAt; k < kUpdates; ++k) {
    const CarverStats s = second.Update(updates[k]);
    EXPECT_EQ(s.cameras_outside_o, 0U) << "update " << k;
  }
  EXPECT_EQ(second.CheckInvariants(), "");
  // Today's restart for comparison: a fresh carver from the restart on
  // (points lose the rays of cameras it never had).
  InMemorySurfaceSink fresh_sink;
  Carver fresh(options, &fresh_sink);
  for (int k = kRestartAt; k < kUpdates; ++k) fresh.Update(updates[k]);

  auto run_surface = [](const Carver& carver, const InMemorySurfaceSink& sink) {
    TriangleMesh live;
    carver.ExtractLiveMesh(&live);
    std::vector<const TriangleMesh*> parts{&live};
    for (const TriangleMesh& c : sink.chunks()) parts.push_back(&c);
    return testing::MergeMeshes(parts);
  };
  const TriangleMesh whole_map = run_surface(whole, whole_sink);
  const TriangleMesh first_frozen = testing::MergeMeshes([&] {
    std::vector<const TriangleMesh*> parts;
    for (const TriangleMesh& c : first_sink.chunks()) parts.push_back(&c);
    return parts;
  }());
  const TriangleMesh first_with_live =
      testing::MergeMeshes(std::vector<const TriangleMesh*>{&first_frozen, &first_live});
  const TriangleMesh carried = run_surface(second, second_sink);
  const TriangleMesh beside = run_surface(fresh, fresh_sink);
  // The map carried on is the uninterrupted one (measured: area 2,133.0
  // against 2,133.0 m^2, 0.01 m^2 built twice, the same topology), where a
  // fresh carver fed the same updates from the restart on builds 161 of its
  // 1,162 m^2 over the surface frozen at the restart.
  const TriangleMesh carried_map =
      testing::MergeMeshes(std::vector<const TriangleMesh*>{&first_frozen, &carried});
  EXPECT_NEAR(testing::SurfaceArea(carried_map), testing::SurfaceArea(whole_map),
              0.01 * testing::SurfaceArea(whole_map));
  EXPECT_LT(testing::AreaBuiltAgain(carried, first_frozen, 0.25),
            0.001 * testing::SurfaceArea(whole_map));
  EXPECT_GT(testing::AreaBuiltAgain(beside, first_with_live, 0.25),
            0.05 * testing::SurfaceArea(beside));
  const TopologyReport topo = AnalyzeTopology(carried_map);
  const TopologyReport whole_topo = AnalyzeTopology(whole_map);
  EXPECT_EQ(topo.non_manifold_edges, 0U);
  EXPECT_EQ(topo.inconsistent_edges, 0U);
  EXPECT_LE(topo.non_manifold_vertices, whole_topo.non_manifold_vertices + 2) << topo.Summary();
  EXPECT_LE(topo.boundary_edges, whole_topo.boundary_edges + 20) << topo.Summary();
}

}  // namespace
}  // namespace edgecarve
