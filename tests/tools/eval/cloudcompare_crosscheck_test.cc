// The tool's ground-truth-to-mesh distances against CloudCompare's
// cloud-to-mesh distance (Debian's cloudcompare, headless), on the same
// files. Skipped when CloudCompare is not installed.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include "core/mesh/ply.h"
#include "drivers/replay/kitti_raw.h"
#include "tests/common/test_support.h"
#include "tests/tools/eval/synthetic_scene.h"
#include "tests/tools/eval/test_meshes.h"
#include "tools/eval/ground_truth.h"
#include "tools/eval/metrics.h"
#include "tools/eval/outputs.h"

namespace edgecarve::eval {
namespace {

namespace fs = std::filesystem;

bool HaveCloudCompare() { return ::edgecarve::testing::RunCommand("command -v CloudCompare") == 0; }

#define REQUIRE_CLOUDCOMPARE()                                                             \
  if (!HaveCloudCompare()) {                                                               \
    GTEST_SKIP() << "CloudCompare not installed (apt-get install --no-install-recommends " \
                    "cloudcompare)";                                                       \
  }

// |C2M distance| of every point of `cloud`, in file order, computed by
// CloudCompare against `mesh`; it runs in `dir` so that nothing it drops
// lands elsewhere.
std::vector<double> CloudCompareDistances(const fs::path& dir, const fs::path& cloud,
                                          const fs::path& mesh) {
  const std::string command =
      "cd " + dir.string() +
      " && QT_QPA_PLATFORM=offscreen CloudCompare -SILENT -NO_TIMESTAMP -AUTO_SAVE OFF "
      "-C_EXPORT_FMT ASC -PREC 8 -SEP SPACE -ADD_HEADER -O " +
      cloud.string() + " -O " + mesh.string() + " -C2M_DIST -SAVE_CLOUDS FILE c2m.asc";
  std::string output;
  const int status = ::edgecarve::testing::RunCommand(command, &output);
  EXPECT_EQ(status, 0) << output;
  std::ifstream in(dir / "c2m.asc");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("//", 0), 0U) << "no header in CloudCompare's output: " << line;
  // Columns are named in the header; take the distance by name.
  std::istringstream header(line.substr(2));
  std::string name;
  int column = -1;
  for (int k = 0; header >> name; ++k) {
    if (name == "C2M_signed_distances") column = k;
  }
  EXPECT_GE(column, 0) << line;
  std::vector<double> distances;
  while (std::getline(in, line)) {
    std::istringstream row(line);
    double value = 0.0;
    for (int k = 0; k <= column; ++k) row >> value;
    distances.push_back(std::abs(value));  // CloudCompare signs by the face normal
  }
  return distances;
}

double Mean(const std::vector<double>& values) {
  double sum = 0.0;
  for (const double v : values) sum += v;
  return values.empty() ? 0.0 : sum / static_cast<double>(values.size());
}

void Write(const TriangleMesh& mesh, const fs::path& path) {
  PlyMetadata metadata;
  std::ofstream out(path, std::ios::binary);
  WritePly(mesh, metadata, out);
}

TEST(CloudCompareCrossCheck, SyntheticBumpyMesh) {
  REQUIRE_CLOUDCOMPARE();
  ::edgecarve::testing::TempDir dir;
  // Float-exact inputs: what the PLY files hold is what both programs read.
  TriangleMesh mesh = testing::Square(-8, 8, -8, 8, 0.0, 40);
  for (auto& v : mesh.vertices) {
    v = v.cast<float>().cast<double>();
    v.z() = static_cast<float>(0.5 * std::sin(0.7 * v.x()) * std::cos(0.4 * v.y()));
  }
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-9.0, 9.0);
  std::uniform_real_distribution<double> h(-1.5, 1.5);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 5000; ++i) {
    points.push_back(Eigen::Vector3d(u(rng), u(rng), h(rng)).cast<float>().cast<double>());
  }
  const GroundTruth gt = testing::GroundTruthOf(points);
  const EvalResult result = Evaluate(mesh, gt, nullptr, EvalOptions{});
  Write(mesh, dir / "mesh.ply");
  WriteErrorCloud(gt, result.gt_errors, 1.0, PlyMetadata{}, dir / "cloud.ply");

  const std::vector<double> cc =
      CloudCompareDistances(dir.path(), dir / "cloud.ply", dir / "mesh.ply");
  ASSERT_EQ(cc.size(), points.size());
  EXPECT_NEAR(Mean(cc), result.gt_to_mesh.mean, 0.01);
  double worst = 0.0;
  for (std::size_t i = 0; i < cc.size(); ++i)
    worst = std::max(worst, std::abs(cc[i] - result.gt_errors[i]));
  EXPECT_LT(worst, 1e-3) << "largest per-point difference";
}

TEST(CloudCompareCrossCheck, KittiVelodyneGroundTruthAgainstAHeightField) {
  REQUIRE_CLOUDCOMPARE();
  EDGECARVE_REQUIRE_KITTI_SAMPLE(drive_dir);
  ::edgecarve::testing::TempDir dir;
  const KittiRawDrive drive = KittiRawDrive::Open(drive_dir);
  const GroundTruth gt = VelodyneGroundTruth(drive, *ParseFrameRange("0:51"), GroundTruthOptions{});
  const TriangleMesh mesh = testing::HeightFieldMesh(gt.points, 0.5);
  Write(mesh, dir / "mesh.ply");

  std::string output;
  const int status = ::edgecarve::testing::RunCommand(
      ::edgecarve::testing::BuiltProgram("edgecarve-eval").string() + " --drive " +
          drive_dir.string() + " --mesh " + (dir / "mesh.ply").string() + " --json --error-cloud " +
          (dir / "gt.ply").string() + " 2>/dev/null",
      &output);
  ASSERT_EQ(status, 0) << output;
  const nlohmann::json json = nlohmann::json::parse(output);
  const double tool_mean = json["gt_to_mesh"]["mean_m"].get<double>();

  const std::vector<double> cc =
      CloudCompareDistances(dir.path(), dir / "gt.ply", dir / "mesh.ply");
  ASSERT_EQ(cc.size(), json["gt_points"].get<std::size_t>());
  const double cc_mean = Mean(cc);
  EXPECT_NEAR(cc_mean, tool_mean, 0.01);
  std::cout << "gt -> mesh mean: edgecarve-eval " << tool_mean << " m, CloudCompare " << cc_mean
            << " m over " << cc.size() << " points\n";
}

}  // namespace
}  // namespace edgecarve::eval
