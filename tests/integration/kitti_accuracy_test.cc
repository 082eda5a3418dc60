// The whole system on the KITTI sample, as a user runs it: edgecarved
// replays the drive with no configuration (lossless, --rate max, so the map
// does not depend on the machine's speed), then edgecarve-eval scores the
// final mesh against the drive's Velodyne scans. Guards the accuracy goal
// (mean Velodyne-to-mesh distance below 0.30 m), the free-space figures
// (docs/CARVING.md, "Free space"), the carving invariant (every live camera
// in carved space after every update), a manifold in every snapshot, and one
// set of defaults: the installed configuration gives the same map.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "core/mesh/mesh_topology.h"
#include "core/mesh/ply.h"
#include "tests/common/test_support.h"

namespace edgecarve::testing {
namespace {

namespace fs = std::filesystem;

std::string Replay(const fs::path& replay_root, const fs::path& dir, const std::string& extra) {
  const std::string daemon = BuiltProgram("edgecarved").string() + extra + " --replay " +
                             replay_root.string() + " --state-dir " + (dir / "state").string() +
                             " --socket " + (dir / "q.sock").string() + " --rate max --once";
  std::string log;
  EXPECT_EQ(RunCommand(daemon, &log), 0) << log;
  return log;
}

TEST(KittiEndToEnd, PlainReplayKeepsSurfaceAndFreeSpace) {
  EDGECARVE_REQUIRE_KITTI_SAMPLE(drive);
  const TempDir dir;
  // The replay root is the folder holding <date>/<date>_drive_<n>_sync.
  const fs::path replay_root = drive.parent_path().parent_path();
  // Snapshots every 0.2 s of the run: each one shows the map mid-drive.
  const fs::path config = dir / "snapshots.yaml";
  std::ofstream(config) << "snapshots:\n  period_s: 0.2\n  keep: 1000\n";
  const std::string log = Replay(replay_root, dir.path(), " --config " + config.string());
  const fs::path mesh = dir / "state" / "latest.ply";
  ASSERT_TRUE(fs::exists(mesh)) << log;
  EXPECT_NE(log.find("carving: 0 updates left a live camera outside carved space"),
            std::string::npos)
      << log;

  int snapshots = 0;
  for (const fs::directory_entry& e : fs::directory_iterator(dir / "state")) {
    const std::string name = e.path().filename().string();
    if (name.rfind("mesh-", 0) != 0 || e.path().extension() != ".ply") continue;
    const TopologyReport topo = AnalyzeTopology(ReadPlyFile(e.path()));
    EXPECT_TRUE(topo.IsOrientedManifold()) << name << ": " << topo.Summary();
    ++snapshots;
  }
  EXPECT_GE(snapshots, 2);

  std::string eval_output;
  ASSERT_EQ(RunCommand(BuiltProgram("edgecarve-eval").string() + " --drive " + drive.string() +
                           " --mesh " + mesh.string() + " --json --no-artifacts",
                       &eval_output),
            0)
      << eval_output;
  // With --json edgecarve-eval prints only the report (as in tests/tools/eval).
  const nlohmann::json result = nlohmann::json::parse(eval_output);
  ASSERT_TRUE(result.contains("gt_to_mesh")) << eval_output;

  const double gt_to_mesh = result["gt_to_mesh"]["mean_m"].get<double>();
  const double fscore = result["fscore"].get<double>();
  EXPECT_LT(gt_to_mesh, 0.30) << "mean Velodyne-to-mesh distance";
  EXPECT_GE(fscore, 0.75);
  const nlohmann::json& topology = result["topology"];
  EXPECT_EQ(topology["non_manifold_edges"].get<int>(), 0);
  EXPECT_EQ(topology["non_manifold_vertices"].get<int>(), 0);
  EXPECT_EQ(topology["inconsistent_edges"].get<int>(), 0);
  EXPECT_TRUE(topology["oriented_manifold"].get<bool>());
  EXPECT_GT(topology["triangles"].get<int>(), 20000);

  // Free space: measured 32.3 % of the laser rays blocked, 44 % in the worst
  // frame, 5.4 % blocked by mesh farther than 0.5 m from every return (false
  // walls; the rest graze a true surface) and 0.00 m^2 in the driven corridor
  // (65 %, 100 %, 43 % and 19.7 m^2 before bridges and the body box,
  // docs/CARVING.md). The margins are for
  // changes elsewhere that move a few points, not for noise: the run is
  // deterministic.
  const nlohmann::json& free_space = result["free_space"];
  const double blocked = free_space["laser"]["blocked"].get<double>();
  const double worst = free_space["laser"]["worst"][0]["blocked"].get<double>();
  const double corridor = free_space["corridor"]["area_m2"].get<double>();
  const double off_surface = free_space["laser_off_surface"]["share"].get<double>();
  EXPECT_LT(blocked, 0.36);
  EXPECT_LT(worst, 0.50);
  EXPECT_LT(off_surface, 0.08);
  EXPECT_LT(corridor, 0.1);
  std::cout << "KITTI end to end: gt -> mesh mean " << gt_to_mesh << " m, F-score " << fscore
            << ", laser rays blocked " << blocked << " (worst frame " << worst
            << ", off the surface " << off_surface << "), corridor " << corridor << " m^2, "
            << topology["triangles"].get<int>() << " triangles, " << snapshots << " snapshots\n";

  // One set of defaults: the installed configuration gives the same map.
  const TempDir installed_dir;
  const fs::path installed = fs::path(EDGECARVE_SOURCE_DIR) / "config" / "edgecarved.yaml";
  Replay(replay_root, installed_dir.path(), " --config " + installed.string());
  const TriangleMesh plain_mesh = ReadPlyFile(mesh);
  const TriangleMesh installed_mesh = ReadPlyFile(installed_dir / "state" / "latest.ply");
  EXPECT_EQ(plain_mesh.triangles, installed_mesh.triangles);
  EXPECT_EQ(plain_mesh.vertices, installed_mesh.vertices);
}

}  // namespace
}  // namespace edgecarve::testing
