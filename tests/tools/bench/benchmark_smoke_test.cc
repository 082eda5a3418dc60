// edgecarve-benchmark end to end on a small generated drive (a smoke test:
// it checks the report is complete and the mesh usable, never a time), and
// edgecarve-eval's refusals on that real pipeline mesh: another frame
// convention, another origin, camera coordinates, no triangles.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>

#include "core/mesh/ply.h"
#include "drivers/replay/kitti_raw.h"
#include "tests/common/test_support.h"

namespace edgecarve {
namespace {

namespace fs = std::filesystem;
using ::edgecarve::testing::BuiltProgram;
using ::edgecarve::testing::RunCommand;

class BenchmarkTool : public ::testing::Test {
 protected:
  void SetUp() override {
    for (const char* program : {"edgecarve-sim", "edgecarve-benchmark", "edgecarve-eval"}) {
      if (!fs::exists(BuiltProgram(program))) GTEST_SKIP() << program << " not built";
    }
    std::string output;
    ASSERT_EQ(RunCommand(BuiltProgram("edgecarve-sim").string() + " --out " +
                             (dir_ / "sim").string() + " --seed 1 --frames 16 --supersampling 1",
                         &output),
              0)
        << output;
    for (const auto& entry : fs::recursive_directory_iterator(dir_ / "sim")) {
      if (entry.path().filename() == "gt_mesh.ply") drive_ = entry.path().parent_path();
    }
    ASSERT_FALSE(drive_.empty()) << "no gt_mesh.ply under " << (dir_ / "sim");
  }

  // Runs the benchmark with --json; the parsed report (empty on failure).
  nlohmann::json Bench(const std::string& flags, const fs::path& mesh) {
    std::string output;
    const int status =
        RunCommand(BuiltProgram("edgecarve-benchmark").string() + " --drive " + drive_.string() +
                       " --mesh " + mesh.string() + " --json " + flags,
                   &output);
    EXPECT_EQ(status, 0) << output;
    // RunCommand merges stderr (log lines, if any) into the output: the
    // report is the last line.
    const std::size_t start = output.rfind("\n{");
    return status == 0
               ? nlohmann::json::parse(output.substr(start == std::string::npos ? 0 : start))
               : nlohmann::json::object();
  }

  int Eval(const fs::path& mesh, std::string* output) {
    return RunCommand(BuiltProgram("edgecarve-eval").string() + " --drive " + drive_.string() +
                          " --mesh " + mesh.string() + " --gt-mesh " +
                          (drive_ / "gt_mesh.ply").string() + " --no-artifacts",
                      output);
  }

  ::edgecarve::testing::TempDir dir_;
  fs::path drive_;
};

TEST_F(BenchmarkTool, ReportsEveryStageAndWritesAnEvaluableMesh) {
  const fs::path mesh_path = dir_ / "mesh.ply";
  const nlohmann::json report = Bench("", mesh_path);
  ASSERT_FALSE(report.empty());
  EXPECT_EQ(report["class"], "BENCH");
  EXPECT_EQ(report["frames"], 16);
  EXPECT_GE(report["keyframes"].get<int>(), 2);
  EXPECT_GE(report["updates"].get<int>(), 2);
  EXPECT_GT(report["accepted_per_keyframe"].get<double>(), 0.0);
  EXPECT_GE(report["extracted_per_keyframe"].get<double>(),
            report["accepted_per_keyframe"].get<double>());
  EXPECT_GT(report["realtime_factor"].get<double>(), 0.0);
  EXPECT_GT(report["peak_rss_mb"].get<double>(), 1.0);
  EXPECT_NEAR(report["sensor_s"].get<double>(), 1.5, 0.01);  // 16 frames at 10 Hz
  for (const char* stage : {"extraction", "tracking", "estimation", "insertion", "shrink", "trace",
                            "grow", "extract", "snapshot", "frame_total"}) {
    SCOPED_TRACE(stage);
    ASSERT_TRUE(report["stages"].contains(stage));
    const nlohmann::json& s = report["stages"][stage];
    EXPECT_GT(s["calls"].get<int>(), 0);
    EXPECT_GE(s["p99_ms"].get<double>(), 0.0);
    EXPECT_GE(s["max_ms"].get<double>(), s["p99_ms"].get<double>());
  }
  EXPECT_EQ(report["stages"]["extraction"]["calls"], 16);
  EXPECT_EQ(report["stages"]["shrink"]["calls"], report["updates"]);

  PlyMetadata metadata;
  const TriangleMesh mesh = ReadPlyFile(mesh_path, &metadata);
  EXPECT_EQ(mesh.triangles.size(), report["triangles"].get<std::size_t>());
  ASSERT_GT(mesh.triangles.size(), 100U);
  EXPECT_EQ(metadata.frame, "enu");
  const KittiRawDrive drive = KittiRawDrive::Open(drive_);
  EXPECT_DOUBLE_EQ(metadata.origin.latitude_deg, drive.Origin().latitude_deg);

  std::string output;
  ASSERT_EQ(Eval(mesh_path, &output), 0) << output;
  EXPECT_NE(output.find("gt -> mesh"), std::string::npos) << output;

  // Same options, same input: same map (the stage times differ, the work does not).
  const nlohmann::json again = Bench("", dir_ / "again.ply");
  EXPECT_EQ(again["triangles"], report["triangles"]);
  EXPECT_EQ(again["points_accepted"], report["points_accepted"]);
}

TEST_F(BenchmarkTool, EvaluationRefusesMeshesThatCannotBeCompared) {
  const fs::path mesh_path = dir_ / "mesh.ply";
  ASSERT_FALSE(Bench("--no-snapshot", mesh_path).empty());
  PlyMetadata metadata;
  const TriangleMesh mesh = ReadPlyFile(mesh_path, &metadata);
  ASSERT_FALSE(mesh.empty());
  auto write = [&](const TriangleMesh& m, const PlyMetadata& md, const std::string& name) {
    std::ofstream out(dir_ / name, std::ios::binary);
    WritePly(m, md, out);
    return dir_ / name;
  };

  PlyMetadata odometry = metadata;
  odometry.frame = "kitti_odometry";
  std::string output;
  EXPECT_EQ(Eval(write(mesh, odometry, "odometry.ply"), &output), 1);
  EXPECT_NE(output.find("frame convention 'kitti_odometry'"), std::string::npos) << output;

  PlyMetadata elsewhere = metadata;
  elsewhere.origin.longitude_deg += 0.01;  // about 740 m east at 48 degrees north
  output.clear();
  EXPECT_EQ(Eval(write(mesh, elsewhere, "elsewhere.ply"), &output), 1);
  EXPECT_NE(output.find("geodetic origin"), std::string::npos) << output;

  // The same surface in camera coordinates of frame 8 (x right, y down, z
  // forward), labelled ENU. Its box overlaps the drive's (the drive starts
  // at the origin), so only the in-view share catches it: about 1 % here.
  const KittiRawDrive drive = KittiRawDrive::Open(drive_);
  TriangleMesh in_camera = mesh;
  const Rigid3d camera_from_world = drive.WorldFromCamera(8).inverse();
  for (auto& v : in_camera.vertices) v = camera_from_world * v;
  output.clear();
  EXPECT_EQ(Eval(write(in_camera, metadata, "camera.ply"), &output), 1);
  EXPECT_NE(output.find("cannot evaluate"), std::string::npos) << output;
  EXPECT_NE(output.find("lie inside a camera image within range"), std::string::npos) << output;

  output.clear();
  EXPECT_EQ(Eval(write(TriangleMesh{}, metadata, "empty.ply"), &output), 1);
  EXPECT_NE(output.find("the mesh has no triangles"), std::string::npos) << output;
}

TEST_F(BenchmarkTool, UsageAndInputErrors) {
  std::string output;
  EXPECT_EQ(RunCommand(BuiltProgram("edgecarve-benchmark").string() + " --json", &output), 2);
  EXPECT_NE(output.find("--drive is required"), std::string::npos) << output;
  output.clear();
  EXPECT_EQ(RunCommand(BuiltProgram("edgecarve-benchmark").string() + " --drive " +
                           drive_.string() + " --detector sift",
                       &output),
            2);
  EXPECT_NE(output.find("unknown detector sift"), std::string::npos) << output;
  output.clear();
  EXPECT_EQ(RunCommand(BuiltProgram("edgecarve-benchmark").string() + " --drive " +
                           (dir_ / "missing").string(),
                       &output),
            1);
  EXPECT_NE(output.find("missing"), std::string::npos) << output;
}

}  // namespace
}  // namespace edgecarve
