// A vehicle switched off and on again where it stood: the real edgecarved
// replays the first part of a generated drive, stops, and a second start
// with --resume replays the rest from the frame where the first stopped
// (drive directories that hold the two parts' images, with the whole
// drive's poses). The second run goes on from the first run's live surface
// (docs/DAEMON.md, "Resume rules"), so the map is the uninterrupted one:
// nothing is left in the driven corridor at the restart point (frozen, that
// live surface kept space the vehicle had not carved yet: 6.7-8.3 m^2 of
// it at these restart frames), and nothing is built twice.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <set>

#include "core/mesh/ply.h"
#include "daemon/state/map_state.h"
#include "drivers/replay/kitti_raw.h"
#include "tests/common/surface_overlap.h"
#include "tests/integration/integration_support.h"
#include "tools/eval/free_space.h"

namespace edgecarve {
namespace {

using testing::BuiltProgram;
using testing::RunCommand;
namespace fs = std::filesystem;

constexpr int kFrames = 1000;

class RestartTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new testing::TempDir();
    std::string output;
    const int rc = RunCommand(
        "'" + BuiltProgram("edgecarve-sim").string() + "' --out '" +
            (root_->path() / "full").string() + "' --frames " + std::to_string(kFrames) +
            " --fps 5 --speed 15 --width 620 --height 188 --fx 360 --fy 360 --cx 310 --cy 94"
            " --no-lidar --no-gt-mesh --supersampling 1 --seed 3 --quiet",
        &output);
    ASSERT_EQ(rc, 0) << output;
    for (const auto& e : fs::recursive_directory_iterator(root_->path() / "full")) {
      if (e.is_directory() && e.path().filename() == "image_00") {
        drive_ = new fs::path(e.path().parent_path());
      }
    }
    ASSERT_NE(drive_, nullptr);
    ASSERT_EQ(Replay(*drive_, root_->path() / "whole", false), 0);
    whole_ = new TriangleMesh(Export(root_->path() / "whole", ""));
  }
  static void TearDownTestSuite() {
    delete whole_;
    delete drive_;
    delete root_;
  }

  // A copy of the drive (symlinks) whose images are frames [first, last):
  // the replay maps those frames, with the whole drive's poses and origin.
  static fs::path Part(const std::string& name, int first, int last) {
    const fs::path date = drive_->parent_path();
    const fs::path part = root_->path() / name / date.filename() / drive_->filename();
    fs::create_directories(part / "image_00" / "data");
    for (const auto& e : fs::directory_iterator(date)) {
      if (e.is_regular_file())
        fs::create_symlink(e.path(), part.parent_path() / e.path().filename());
    }
    fs::create_symlink(*drive_ / "oxts", part / "oxts");
    fs::copy_file(*drive_ / "image_00" / "timestamps.txt", part / "image_00" / "timestamps.txt");
    for (int i = first; i < last; ++i) {
      char name_buffer[32];
      std::snprintf(name_buffer, sizeof name_buffer, "%010d.png", i);
      fs::create_symlink(*drive_ / "image_00" / "data" / name_buffer,
                         part / "image_00" / "data" / name_buffer);
    }
    return part;
  }
  static int Replay(const fs::path& drive, const fs::path& state, bool resume) {
    std::string output;
    return RunCommand("'" + BuiltProgram("edgecarved").string() + "' --replay '" + drive.string() +
                          "' --state-dir '" + state.string() + "' --socket '" +
                          (state.parent_path() / "q.sock").string() + "' --rate max --once" +
                          (resume ? " --resume" : "") + " > '" + state.string() + ".log'",
                      &output);
  }
  static TriangleMesh Export(const fs::path& state, const std::string& extra) {
    std::string output;
    const fs::path out = state.string() + (extra.empty() ? "" : "-run") + ".ply";
    if (RunCommand("'" + BuiltProgram("edgecarvectl").string() + "' export --state-dir '" +
                       state.string() + "' -o '" + out.string() + "' " + extra,
                   &output) != 0) {
      ADD_FAILURE() << output;
      return {};
    }
    return ReadPlyFile(out);
  }
  // Mesh area in the vehicle body box swept over frames [first, last).
  static double CorridorArea(const TriangleMesh& mesh, int first, int last) {
    const KittiRawDrive drive = KittiRawDrive::Open(*drive_);
    std::vector<Rigid3d> poses;
    for (int i = first; i < last; ++i) poses.push_back(drive.WorldFromCamera(i));
    return eval::DrivenCorridor(mesh, poses, eval::BodyBox::ForCameraHeight(1.65)).area_m2;
  }

  static testing::TempDir* root_;
  static fs::path* drive_;
  static TriangleMesh* whole_;
};

testing::TempDir* RestartTest::root_ = nullptr;
fs::path* RestartTest::drive_ = nullptr;
TriangleMesh* RestartTest::whole_ = nullptr;

TEST_F(RestartTest, ARestartWhereTheVehicleStoodGoesOnWithTheSameMap) {
  for (const int restart : {200, 700}) {
    SCOPED_TRACE("restart at frame " + std::to_string(restart));
    const std::string tag = std::to_string(restart);
    const fs::path state = root_->path() / ("state-" + tag);
    ASSERT_EQ(Replay(Part("a-" + tag, 0, restart), state, false), 0);
    ASSERT_EQ(Replay(Part("b-" + tag, restart, kFrames), state, true), 0);
    const std::string log = testing::ReadFile(state.string() + ".log");
    EXPECT_NE(log.find("carrying on the live surface of run 1"), std::string::npos) << log;
    EXPECT_NE(log.find("carried on the earlier run's live surface"), std::string::npos) << log;

    const TriangleMesh map = Export(state, "");
    const TriangleMesh first = Export(state, "--run 1");
    const TriangleMesh second = Export(state, "--run 2");
    const double whole_area = testing::SurfaceArea(*whole_);
    const double area = testing::SurfaceArea(map);
    const double again = testing::AreaBuiltAgain(second, first, 0.25);
    const int from = restart - 20, to = restart + 40;
    const double corridor = CorridorArea(map, from, to);
    std::printf(
        "restart at %d: map %.0f m^2 (uninterrupted %.0f), built again %.1f m^2, "
        "corridor over frames %d-%d %.2f m^2 (uninterrupted %.2f)\n",
        restart, area, whole_area, again, from, to, corridor, CorridorArea(*whole_, from, to));
    EXPECT_NEAR(area, whole_area, 0.02 * whole_area);
    EXPECT_LT(again, 0.002 * whole_area);
    EXPECT_LE(corridor, CorridorArea(*whole_, from, to) + 0.05);
    const StateDirectory dir = LoadStateDirectory(state);
    ASSERT_EQ(dir.maps.size(), 1U);
    EXPECT_EQ(dir.maps[0].carried_runs, (std::set<std::uint64_t>{1}));
    EXPECT_TRUE(dir.maps[0].frozen_runs.empty()) << "nothing frozen at the restart";
  }
}

}  // namespace
}  // namespace edgecarve
