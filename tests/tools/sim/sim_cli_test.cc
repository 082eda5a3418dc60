// The edgecarve-sim program: exit codes and messages for bad command lines,
// a small successful run.
#include <gtest/gtest.h>

#include <fstream>

#include "tests/common/test_support.h"

namespace edgecarve::testing {
namespace {

std::string Sim() { return BuiltProgram("edgecarve-sim").string(); }

TEST(SimCli, HelpPrintsUsage) {
  std::string output;
  EXPECT_EQ(RunCommand(Sim() + " --help", &output), 0);
  EXPECT_NE(output.find("Usage: edgecarve-sim --out DIR"), std::string::npos);
  EXPECT_NE(output.find("--moving-car"), std::string::npos);
}

TEST(SimCli, BadOptionsAreUsageErrors) {
  TempDir dir;
  const std::string out = " --out " + dir.path().string();
  const struct {
    std::string args, message;
  } cases[] = {
      {out + " --speed -3", "speed"},
      {out + " --frames 0", "frames must be positive"},
      {out + " --frames ten", "not an integer"},
      {out + " --fps 0", "fps"},
      {out + " --bogus", "unknown option '--bogus'"},
      {out + " --path spiral", "unknown shape"},
      {out + " --supersampling 9", "supersampling"},
      {out + " --origin 48.1,11.5", "LAT,LON,ALT"},
      {out + " --start-time yesterday", "--start-time"},
      {" --frames 3", "--out DIR is required"},
      {out + " --frames", "missing value"},
  };
  for (const auto& c : cases) {
    std::string output;
    EXPECT_EQ(RunCommand(Sim() + c.args, &output), 2) << c.args;
    EXPECT_NE(output.find(c.message), std::string::npos) << c.args << ": " << output;
  }
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(SimCli, UnwritableOutputIsARuntimeError) {
  TempDir dir;
  // A regular file where a directory is needed fails even for root.
  std::ofstream(dir / "file") << "x";
  std::string output;
  EXPECT_EQ(RunCommand(Sim() + " --frames 2 --no-lidar --out " + (dir / "file").string(), &output),
            1);
  EXPECT_NE(output.find("edgecarve-sim: error:"), std::string::npos) << output;
  EXPECT_NE(output.find("cannot create directory"), std::string::npos) << output;
}

TEST(SimCli, SmallDriveSucceeds) {
  TempDir dir;
  std::string output;
  ASSERT_EQ(RunCommand(Sim() + " --frames 3 --lidar-azimuth-steps 100 --path straight --out " +
                           dir.path().string(),
                       &output),
            0)
      << output;
  EXPECT_NE(output.find("wrote 3 frames"), std::string::npos) << output;
  const auto drive = dir.path() / "2026_03_14" / "2026_03_14_drive_0001_sync";
  EXPECT_TRUE(std::filesystem::exists(drive / "image_00" / "data" / "0000000002.png"));
  EXPECT_TRUE(std::filesystem::exists(drive / "velodyne_points" / "data" / "0000000002.bin"));
  EXPECT_TRUE(std::filesystem::exists(drive / "gt_mesh.ply"));
}

}  // namespace
}  // namespace edgecarve::testing
