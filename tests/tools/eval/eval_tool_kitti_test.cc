// edgecarve-eval end to end on the KITTI sample: a height-field mesh made
// from the drive's own ground truth, evaluated by the installed program.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <fstream>

#include "core/mesh/ply.h"
#include "drivers/replay/kitti_raw.h"
#include "tests/common/test_support.h"
#include "tests/tools/eval/test_meshes.h"
#include "tools/eval/artifacts.h"
#include "tools/eval/ground_truth.h"
#include "tools/eval/metrics.h"

namespace edgecarve::eval {
namespace {

constexpr const char* kFrames = "10:20";

struct Fixture {
  KittiRawDrive drive;
  GroundTruth gt;
  TriangleMesh mesh;
  PlyMetadata metadata;
};

Fixture Make(const std::filesystem::path& drive_dir) {
  KittiRawDrive drive = KittiRawDrive::Open(drive_dir);
  GroundTruth gt = VelodyneGroundTruth(drive, *ParseFrameRange(kFrames), GroundTruthOptions{});
  TriangleMesh mesh = testing::HeightFieldMesh(gt.points, 0.5);
  PlyMetadata metadata;
  metadata.origin = drive.Origin();
  metadata.frame = "enu";
  return {std::move(drive), std::move(gt), std::move(mesh), metadata};
}

void Write(const TriangleMesh& mesh, const PlyMetadata& metadata,
           const std::filesystem::path& path) {
  std::ofstream out(path, std::ios::binary);
  WritePly(mesh, metadata, out);
}

std::string EvalCommand(const std::filesystem::path& drive, const std::filesystem::path& mesh) {
  return ::edgecarve::testing::BuiltProgram("edgecarve-eval").string() + " --drive " +
         drive.string() + " --mesh " + mesh.string() + " --frames " + kFrames;
}

TEST(EvalToolKitti, JsonMatchesTheLibraryAndPicturesAreWritten) {
  EDGECARVE_REQUIRE_KITTI_SAMPLE(drive_dir);
  ::edgecarve::testing::TempDir dir;
  const Fixture f = Make(drive_dir);
  ASSERT_GT(f.gt.points.size(), 10000U);
  ASSERT_GT(f.mesh.triangles.size(), 1000U);
  Write(f.mesh, f.metadata, dir / "mesh.ply");

  std::string output;
  const int status = ::edgecarve::testing::RunCommand(EvalCommand(drive_dir, dir / "mesh.ply") +
                                                          " --json --out-dir " +
                                                          (dir / "out").string() + " 2>/dev/null",
                                                      &output);
  ASSERT_EQ(status, 0) << output;
  const nlohmann::json json = nlohmann::json::parse(output);
  EXPECT_EQ(json["class"], "EVAL");
  EXPECT_EQ(json["ground_truth"], "velodyne");
  EXPECT_EQ(json["frames"]["count"], 10);
  EXPECT_EQ(json["gt_points"], f.gt.points.size());
  EXPECT_TRUE(json["artifacts"].contains("count"));
  EXPECT_TRUE(json["artifacts"].contains("on_camera_path"));

  // The program and the library agree (Velodyne ground truth: the mesh was
  // stored as float, hence the tolerance).
  const EvalResult r = Evaluate(f.mesh, f.gt, nullptr, EvalOptions{});
  EXPECT_NEAR(json["gt_to_mesh"]["mean_m"].get<double>(), r.gt_to_mesh.mean, 1e-4);
  EXPECT_NEAR(json["recall"].get<double>(), r.recall, 1e-3);
  // A height field of the points themselves fits most of them closely
  // (the ground); facades and poles are what it misses.
  EXPECT_LT(r.gt_to_mesh.median, 0.2);
  EXPECT_GT(r.recall, 0.6);
  EXPECT_GT(json["topology"]["boundary_edges"].get<int>(), 0);
  // Consistently oriented, never three triangles on an edge; cells touching
  // only at a corner pinch vertices, as the analysis must see.
  EXPECT_EQ(json["topology"]["non_manifold_edges"].get<int>(), 0);
  EXPECT_EQ(json["topology"]["inconsistent_edges"].get<int>(), 0);
  EXPECT_GT(json["topology"]["non_manifold_vertices"].get<int>(), 0);

  PlyMetadata cloud_metadata;
  const PlyPointCloud cloud =
      ReadPlyPointCloudFile(dir / "out" / "error_cloud.ply", &cloud_metadata);
  EXPECT_EQ(cloud.points.size(), f.gt.points.size());
  ASSERT_NE(cloud.Scalar("error_m"), nullptr);
  EXPECT_EQ(cloud.colors.size(), cloud.points.size());
  EXPECT_EQ(cloud_metadata.frame, "enu");
  EXPECT_TRUE(cloud_metadata.origin.valid);
  const cv::Mat top = cv::imread((dir / "out" / "error_topdown.png").string());
  EXPECT_GT(top.cols, 100);
  const cv::Mat view = cv::imread((dir / "out" / "view.png").string(), cv::IMREAD_GRAYSCALE);
  EXPECT_EQ(view.cols, f.drive.Intrinsics().width);
  EXPECT_EQ(view.rows, 2 * f.drive.Intrinsics().height);  // camera image above the render
  // The ground in front of the car is rendered.
  EXPECT_GT(view.at<std::uint8_t>(view.rows - 10, view.cols / 2), 0);

  std::string summary;
  ASSERT_EQ(::edgecarve::testing::RunCommand(EvalCommand(drive_dir, dir / "mesh.ply"), &summary),
            0);
  EXPECT_NE(summary.find("gt -> mesh"), std::string::npos) << summary;
  EXPECT_NE(summary.find("F-score"), std::string::npos) << summary;
}

TEST(EvalToolKitti, SheetFloatingInFrontOfTheCarIsACriticalArtifact) {
  EDGECARVE_REQUIRE_KITTI_SAMPLE(drive_dir);
  const Fixture f = Make(drive_dir);
  // A 2 m x 1 m sheet hanging 6 m ahead of frame 12's camera (on the road
  // the car drives along in frames 17 and 18), from the camera's height
  // down: the Velodyne saw the road through it.
  TriangleMesh sheet = testing::Square(-1.0, 1.0, 0.0, 1.0, 6.0, 4);
  const Rigid3d world_from_camera = f.drive.WorldFromCamera(12);
  for (auto& v : sheet.vertices) v = world_from_camera * v;
  TriangleMesh with_sheet = f.mesh;
  const auto base = static_cast<std::uint32_t>(with_sheet.vertices.size());
  with_sheet.vertices.insert(with_sheet.vertices.end(), sheet.vertices.begin(),
                             sheet.vertices.end());
  for (auto t : sheet.triangles)
    with_sheet.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});

  const ArtifactOptions options;
  auto count = [&](const TriangleMesh& mesh) {
    const EvalResult r = Evaluate(mesh, f.gt, nullptr, EvalOptions{});
    const auto free_space =
        FreeSpaceFromVelodyne(f.drive, f.gt.views, r.view_samples.points, 30.0, options);
    return CountArtifacts(mesh, r.view_samples, free_space, f.gt.views, options);
  };
  const ArtifactReport before = count(f.mesh);
  const ArtifactReport after = count(with_sheet);
  EXPECT_EQ(after.artifacts, before.artifacts + 1);
  EXPECT_EQ(after.artifacts_on_path, before.artifacts_on_path + 1);
  EXPECT_GT(after.free_space_area_m2, before.free_space_area_m2 + 1.5);
  EXPECT_LT(after.free_space_area_m2, before.free_space_area_m2 + 2.5);
}

TEST(EvalToolKitti, RejectsMeshesThatCannotBeCompared) {
  EDGECARVE_REQUIRE_KITTI_SAMPLE(drive_dir);
  ::edgecarve::testing::TempDir dir;
  const Fixture f = Make(drive_dir);

  PlyMetadata odometry = f.metadata;
  odometry.frame = "kitti_odometry";
  Write(f.mesh, odometry, dir / "odometry.ply");
  std::string output;
  EXPECT_EQ(::edgecarve::testing::RunCommand(EvalCommand(drive_dir, dir / "odometry.ply"), &output),
            1);
  EXPECT_NE(output.find("frame convention 'kitti_odometry'"), std::string::npos) << output;

  // A mesh in camera coordinates of frame 0 without metadata: no overlap.
  TriangleMesh moved = f.mesh;
  const Rigid3d camera_from_world = f.drive.WorldFromCamera(0).inverse();
  for (auto& v : moved.vertices) v = camera_from_world * v + Eigen::Vector3d(0, 0, 1000.0);
  PlyMetadata bare;
  bare.frame = "enu";
  Write(moved, bare, dir / "moved.ply");
  output.clear();
  EXPECT_EQ(::edgecarve::testing::RunCommand(EvalCommand(drive_dir, dir / "moved.ply"), &output),
            1);
  EXPECT_NE(output.find("does not overlap"), std::string::npos) << output;

  Write(TriangleMesh{}, f.metadata, dir / "empty.ply");
  output.clear();
  EXPECT_EQ(::edgecarve::testing::RunCommand(EvalCommand(drive_dir, dir / "empty.ply"), &output),
            1);
  EXPECT_NE(output.find("the mesh has no triangles"), std::string::npos) << output;

  output.clear();
  EXPECT_EQ(::edgecarve::testing::RunCommand(EvalCommand(drive_dir, dir / "missing.ply"), &output),
            1);
  EXPECT_NE(output.find("cannot open"), std::string::npos) << output;

  output.clear();
  EXPECT_EQ(::edgecarve::testing::RunCommand(
                EvalCommand(drive_dir, dir / "empty.ply") + " --frames 40:99", &output),
            1);
  EXPECT_NE(output.find("not within the drive's 51 frames"), std::string::npos) << output;

  output.clear();
  EXPECT_EQ(
      ::edgecarve::testing::RunCommand(
          ::edgecarve::testing::BuiltProgram("edgecarve-eval").string() + " --mesh x.ply", &output),
      2);
  EXPECT_NE(output.find("--drive is required"), std::string::npos) << output;
}

}  // namespace
}  // namespace edgecarve::eval
