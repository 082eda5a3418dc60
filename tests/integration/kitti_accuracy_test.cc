// The whole system on the KITTI sample, as installed: edgecarved replays the
// drive with config/edgecarved.yaml (lossless, --rate max, so the map does not
// depend on the machine's speed), then edgecarve-eval scores the final mesh
// against the drive's Velodyne scans. Guards the back-end issue's accuracy
// goal (mean Velodyne-to-mesh distance below 0.30 m) and the manifold output.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <iostream>
#include <string>

#include "tests/common/test_support.h"

namespace edgecarve::testing {
namespace {

namespace fs = std::filesystem;

TEST(KittiEndToEnd, InstalledConfigurationMeetsTheAccuracyGoal) {
  EDGECARVE_REQUIRE_KITTI_SAMPLE(drive);
  const TempDir dir;
  // The replay root is the folder holding <date>/<date>_drive_<n>_sync.
  const fs::path replay_root = drive.parent_path().parent_path();
  const fs::path config = fs::path(EDGECARVE_SOURCE_DIR) / "config" / "edgecarved.yaml";
  const std::string daemon = BuiltProgram("edgecarved").string() + " --config " + config.string() +
                             " --replay " + replay_root.string() + " --state-dir " +
                             (dir / "state").string() + " --socket " + (dir / "q.sock").string() +
                             " --rate max --once";
  std::string daemon_log;
  ASSERT_EQ(RunCommand(daemon, &daemon_log), 0) << daemon_log;
  const fs::path mesh = dir / "state" / "latest.ply";
  ASSERT_TRUE(fs::exists(mesh)) << daemon_log;

  std::string eval_output;
  ASSERT_EQ(RunCommand(BuiltProgram("edgecarve-eval").string() + " --drive " + drive.string() +
                           " --mesh " + mesh.string() + " --json",
                       &eval_output),
            0)
      << eval_output;
  // With --json edgecarve-eval prints only the report (as in tests/tools/eval).
  const nlohmann::json result = nlohmann::json::parse(eval_output);
  ASSERT_TRUE(result.contains("gt_to_mesh")) << eval_output;

  const double gt_to_mesh = result["gt_to_mesh"]["mean_m"].get<double>();
  EXPECT_LT(gt_to_mesh, 0.30) << "mean Velodyne-to-mesh distance";
  EXPECT_GT(result["fscore"].get<double>(), 0.70);
  const nlohmann::json& topology = result["topology"];
  EXPECT_EQ(topology["non_manifold_edges"].get<int>(), 0);
  EXPECT_EQ(topology["non_manifold_vertices"].get<int>(), 0);
  EXPECT_EQ(topology["inconsistent_edges"].get<int>(), 0);
  EXPECT_TRUE(topology["oriented_manifold"].get<bool>());
  EXPECT_GT(topology["triangles"].get<int>(), 20000);
  std::cout << "KITTI end to end: gt -> mesh mean " << gt_to_mesh << " m, F-score "
            << result["fscore"].get<double>() << ", " << topology["triangles"].get<int>()
            << " triangles\n";
}

}  // namespace
}  // namespace edgecarve::testing
