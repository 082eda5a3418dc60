// edgecarve-eval end to end on the KITTI sample: a height-field mesh made
// from the drive's own ground truth, evaluated by the installed program.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <fstream>

#include "core/mesh/ply.h"
#include "drivers/replay/kitti_raw.h"
#include "tests/common/test_support.h"
#include "tests/tools/eval/test_meshes.h"
#include "tools/eval/artifacts.h"
#include "tools/eval/free_space.h"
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

  // Free space: the program's figures are the library's.
  const nlohmann::json& fs = json["free_space"];
  ASSERT_TRUE(fs.is_object()) << json.dump();
  EXPECT_DOUBLE_EQ(fs["tau_m"].get<double>(), 0.5);
  const MeshRayCaster caster(f.mesh);
  const LaserRayTests tests = LaserFreeSpace(
      f.gt.views, f.gt.intrinsics,
      [&](std::size_t i) { return DriveLaserScan(f.drive, f.gt.views[i].frame); }, caster,
      FreeSpaceOptions{});
  // Every in-view return is a ray: as many as the ground truth's raw points.
  EXPECT_EQ(fs["laser"]["rays"], f.gt.raw_points);
  EXPECT_EQ(tests.laser.overall.rays(), f.gt.raw_points);
  // The mesh was stored as float: a few rays may change class.
  EXPECT_NEAR(fs["laser"]["blocked"].get<double>(), tests.laser.overall.BlockedShare(), 1e-3);
  EXPECT_NEAR(fs["camera"]["agree"].get<double>(), tests.camera.overall.AgreeShare(), 1e-3);
  for (const char* key : {"laser", "camera"}) {
    const nlohmann::json& test = fs[key];
    EXPECT_NEAR(
        test["blocked"].get<double>() + test["agree"].get<double>() + test["beyond"].get<double>(),
        1.0, 1e-9);
    ASSERT_EQ(test["bands"].size(), 3U);
    EXPECT_EQ(test["bands"][1]["min_m"], 10.0);
    EXPECT_EQ(test["bands"][1]["max_m"], 20.0);
    ASSERT_EQ(test["depth_bands"].size(), 3U);
    int band_rays = 0;
    for (const auto& band : test["bands"]) band_rays += band["rays"].get<int>();
    EXPECT_EQ(band_rays, test["rays"].get<int>());
    ASSERT_EQ(test["per_frame"].size(), 10U);
    EXPECT_EQ(test["per_frame"][0]["frame"], 10);
    ASSERT_EQ(test["worst"].size(), 5U);
    EXPECT_GE(test["worst"][0]["blocked"].get<double>(), test["worst"][4]["blocked"].get<double>());
  }
  EXPECT_TRUE(fs["gt_surface"].is_null());
  // The corridor is swept over the used frames but the first five.
  EXPECT_EQ(fs["corridor"]["frames"]["first"], 15);
  EXPECT_EQ(fs["corridor"]["frames"]["last"], 20);
  EXPECT_EQ(fs["corridor"]["camera_height_source"], "velodyne");
  // KITTI's camera 0 is about 1.65 m above the road.
  EXPECT_NEAR(fs["corridor"]["camera_height_m"].get<double>(), 1.65, 0.1);
  EXPECT_GE(fs["corridor"]["area_m2"].get<double>(), 0.0);
  // Pictures: the worst frame's and the middle frame's returns, the map.
  const int worst = fs["laser"]["worst"][0]["frame"].get<int>();
  for (const int frame : {worst, 15}) {
    char name[64];
    std::snprintf(name, sizeof(name), "free_space_frame_%04d.png", frame);
    const cv::Mat picture = cv::imread((dir / "out" / name).string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(picture.empty()) << name;
    EXPECT_EQ(picture.cols, f.drive.Intrinsics().width);
    EXPECT_GT(picture.rows, f.drive.Intrinsics().height);  // image and a legend
  }
  const cv::Mat map = cv::imread((dir / "out" / "free_space_topdown.png").string());
  EXPECT_GT(map.cols, 100);

  std::string summary;
  ASSERT_EQ(
      ::edgecarve::testing::RunCommand(
          EvalCommand(drive_dir, dir / "mesh.ply") + " --no-free-space --no-artifacts", &summary),
      0);
  EXPECT_NE(summary.find("gt -> mesh"), std::string::npos) << summary;
  EXPECT_NE(summary.find("F-score"), std::string::npos) << summary;
  EXPECT_EQ(summary.find("laser rays"), std::string::npos) << summary;
  std::string no_free_space;
  ASSERT_EQ(::edgecarve::testing::RunCommand(
                EvalCommand(drive_dir, dir / "mesh.ply") + " --no-free-space --no-artifacts --json",
                &no_free_space),
            0);
  EXPECT_TRUE(nlohmann::json::parse(no_free_space)["free_space"].is_null());
}

// Returns of one scan each made a tiny facet across its own laser ray: the
// mesh is exactly where the laser saw surface, so hardly a ray is blocked.
TEST(EvalToolKitti, FacetsAtTheReturnsAreNotBlocked) {
  EDGECARVE_REQUIRE_KITTI_SAMPLE(drive_dir);
  const KittiRawDrive drive = KittiRawDrive::Open(drive_dir);
  const std::vector<CameraView> views = ViewsOf(drive, *ParseFrameRange("12"));
  const LaserScan scan = DriveLaserScan(drive, 12);
  TriangleMesh facets;
  for (const Eigen::Vector3d& p : scan.points_in_world) {
    const Eigen::Vector3d ray = (p - scan.centre_in_world).normalized();
    const Eigen::Vector3d side = ray.unitOrthogonal() * 0.02;
    const Eigen::Vector3d up = ray.cross(side);
    const auto base = static_cast<std::uint32_t>(facets.vertices.size());
    facets.vertices.push_back(p + side);
    facets.vertices.push_back(p - 0.5 * side + 0.87 * up);
    facets.vertices.push_back(p - 0.5 * side - 0.87 * up);
    facets.triangles.push_back({base, base + 1, base + 2});
  }
  const MeshRayCaster caster(facets);
  const LaserRayTests tests = LaserFreeSpace(
      views, drive.Intrinsics(), [&](std::size_t) { return scan; }, caster, FreeSpaceOptions{});
  ASSERT_GT(tests.laser.overall.rays(), 5000U);
  // Facets of nearer returns that lie within 2 cm of a ray block it; the
  // scan's rings are farther apart than that almost everywhere.
  EXPECT_LT(tests.laser.overall.BlockedShare(), 0.01);
  EXPECT_GT(tests.laser.overall.AgreeShare(), 0.99);
}

// A 1 m x 1 m sheet hung across the road 6 m ahead of frame 12's camera:
// exactly the laser rays through it become blocked, and it adds its whole
// area and its triangles to the driven corridor.
TEST(EvalToolKitti, SheetAcrossTheRoadBlocksItsRaysAndFillsTheCorridor) {
  EDGECARVE_REQUIRE_KITTI_SAMPLE(drive_dir);
  const Fixture f = Make(drive_dir);
  TriangleMesh sheet = testing::Square(-0.5, 0.5, 0.2, 1.2, 6.0, 4);
  const Rigid3d world_from_camera = f.drive.WorldFromCamera(12);
  for (auto& v : sheet.vertices) v = world_from_camera * v;
  TriangleMesh with_sheet = f.mesh;
  const auto base = static_cast<std::uint32_t>(with_sheet.vertices.size());
  with_sheet.vertices.insert(with_sheet.vertices.end(), sheet.vertices.begin(),
                             sheet.vertices.end());
  for (auto t : sheet.triangles)
    with_sheet.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});

  const FreeSpaceOptions options;
  auto scan = [&](std::size_t i) { return DriveLaserScan(f.drive, f.gt.views[i].frame); };
  const MeshRayCaster before_caster(f.mesh);
  const MeshRayCaster after_caster(with_sheet);
  const LaserRayTests before =
      LaserFreeSpace(f.gt.views, f.gt.intrinsics, scan, before_caster, options);
  const LaserRayTests after =
      LaserFreeSpace(f.gt.views, f.gt.intrinsics, scan, after_caster, options);
  ASSERT_EQ(before.rays.size(), after.rays.size());
  // The rays that cross the sheet more than tau before their return (in
  // frame 12's camera coordinates), in the order of the tests' rays: every
  // frame's laser may pass through it.
  const Rigid3d sheet_from_world = world_from_camera.inverse();
  std::vector<std::uint8_t> crosses;
  for (std::size_t i = 0; i < f.gt.views.size(); ++i) {
    const LaserScan s = scan(i);
    const Eigen::Vector3d c = sheet_from_world * s.centre_in_world;
    for (const Eigen::Vector3d& point : s.points_in_world) {
      const Eigen::Vector3d in_camera = f.gt.views[i].camera_from_world * point;
      const auto pixel = f.gt.intrinsics.Project(in_camera);
      if (in_camera.norm() > 30.0 || !pixel || !f.gt.intrinsics.Contains(*pixel)) continue;
      const Eigen::Vector3d p = sheet_from_world * point;
      bool through = false;
      if ((p.z() - 6.0) * (c.z() - 6.0) < 0.0) {
        const double t = (6.0 - c.z()) / (p.z() - c.z());
        const Eigen::Vector3d x = c + t * (p - c);
        through = std::abs(x.x()) <= 0.5 && x.y() >= 0.2 && x.y() <= 1.2 &&
                  (1.0 - t) * (p - c).norm() > options.tau_m;
      }
      crosses.push_back(through ? 1 : 0);
    }
  }
  ASSERT_EQ(crosses.size(), after.rays.size());
  std::size_t crossing = 0;
  std::size_t newly_blocked = 0;
  std::size_t frame_12 = 0;
  for (std::size_t k = 0; k < after.rays.size(); ++k) {
    const bool through = crosses[k] != 0;
    crossing += through ? 1 : 0;
    if (through) {
      EXPECT_EQ(after.rays[k].laser, RayClass::kBlocked) << k;
    } else {
      EXPECT_EQ(after.rays[k].laser, before.rays[k].laser) << k;
    }
    if (through && before.rays[k].laser != RayClass::kBlocked) ++newly_blocked;
    if (through && after.rays[k].view == 12 - f.gt.views.front().frame) ++frame_12;
  }
  EXPECT_GT(frame_12, 200U);
  EXPECT_GT(crossing, 200U);
  EXPECT_EQ(after.laser.overall.blocked, before.laser.overall.blocked + newly_blocked);

  // The car drives through the sheet's place in frames 17 to 19: all of it
  // is inside the swept body box.
  std::vector<Rigid3d> poses;
  for (std::size_t k = 5; k < f.drive.NumFrames(); ++k) poses.push_back(f.drive.WorldFromCamera(k));
  const BodyBox box = BodyBox::ForCameraHeight(1.65);
  const CorridorReport corridor_before = DrivenCorridor(f.mesh, poses, box);
  const CorridorReport corridor_after = DrivenCorridor(with_sheet, poses, box);
  EXPECT_NEAR(corridor_after.area_m2 - corridor_before.area_m2, 1.0, 1e-6);
  EXPECT_EQ(corridor_after.triangles, corridor_before.triangles + sheet.triangles.size());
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

  output.clear();
  EXPECT_EQ(::edgecarve::testing::RunCommand(
                EvalCommand(drive_dir, dir / "x.ply") + " --blocked-view-frame 12", &output),
            2);
  EXPECT_NE(output.find("--blocked-view-frame needs --out-dir"), std::string::npos) << output;
  output.clear();
  EXPECT_EQ(::edgecarve::testing::RunCommand(
                EvalCommand(drive_dir, dir / "x.ply") + " --body-box 1 0 0 1 0 1", &output),
            2);
  EXPECT_NE(output.find("x_min < x_max"), std::string::npos) << output;
}

}  // namespace
}  // namespace edgecarve::eval
