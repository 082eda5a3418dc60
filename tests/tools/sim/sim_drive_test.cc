// A generated drive read back by the project's KITTI raw reader: the
// reader's poses reproduce the renderer's projections, its images and
// records are the simulator's, and the Velodyne points lie on gt_mesh.ply.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <tuple>

#include "core/mesh/ply.h"
#include "drivers/replay/kitti_raw.h"
#include "tests/common/test_support.h"
#include "tools/sim/kitti_writer.h"
#include "tools/sim/simulator.h"

namespace edgecarve::sim {
namespace {

SimOptions ShortDrive() {
  SimOptions options;
  options.frames = 6;
  options.path = PathShape::kJunctionTurns;
  options.lidar_azimuth_steps = 400;
  options.seed = 11;
  options.lidar_world_ply = true;
  return options;
}

// Distance from p to triangle abc (closest point by Voronoi regions).
double PointTriangleDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                             const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return (p - a).norm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return (p - b).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + ab * (d1 / (d1 - d3)))).norm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return (p - c).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + ac * (d2 / (d2 - d6)))).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return (p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))))).norm();
  }
  const double denom = 1.0 / (va + vb + vc);
  return (p - (a + ab * (vb * denom) + ac * (vc * denom))).norm();
}

// Triangles bucketed by the 2 m cells their bounding boxes touch.
class TriangleGrid {
 public:
  explicit TriangleGrid(const TriangleMesh& mesh) : mesh_(mesh) {
    for (std::uint32_t t = 0; t < mesh.triangles.size(); ++t) {
      Eigen::AlignedBox3d box;
      for (const auto v : mesh.triangles[t]) box.extend(mesh.vertices[v]);
      const auto lo = Cell(box.min()), hi = Cell(box.max());
      for (int x = std::get<0>(lo); x <= std::get<0>(hi); ++x)
        for (int y = std::get<1>(lo); y <= std::get<1>(hi); ++y)
          for (int z = std::get<2>(lo); z <= std::get<2>(hi); ++z) cells_[{x, y, z}].push_back(t);
    }
  }
  double Distance(const Eigen::Vector3d& p) const {
    double best = 1e300;
    const auto c = Cell(p);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it =
              cells_.find({std::get<0>(c) + dx, std::get<1>(c) + dy, std::get<2>(c) + dz});
          if (it == cells_.end()) continue;
          for (const std::uint32_t t : it->second) {
            const auto& tri = mesh_.triangles[t];
            best = std::min(best,
                            PointTriangleDistance(p, mesh_.vertices[tri[0]], mesh_.vertices[tri[1]],
                                                  mesh_.vertices[tri[2]]));
          }
        }
    return best;
  }

 private:
  static std::tuple<int, int, int> Cell(const Eigen::Vector3d& p) {
    return {static_cast<int>(std::floor(p.x() / 2.0)), static_cast<int>(std::floor(p.y() / 2.0)),
            static_cast<int>(std::floor(p.z() / 2.0))};
  }
  const TriangleMesh& mesh_;
  std::map<std::tuple<int, int, int>, std::vector<std::uint32_t>> cells_;
};

class SimDriveTest : public ::testing::Test {
 protected:
  void SetUp() override {
    options_ = ShortDrive();
    summary_ = WriteDrive(options_, dir_.path());
  }
  testing::TempDir dir_;
  SimOptions options_;
  DriveSummary summary_;
};

TEST_F(SimDriveTest, LayoutIsKittiRaw) {
  const std::filesystem::path date = dir_.path() / KittiDate(options_.start_time_ns);
  EXPECT_EQ(summary_.drive_dir, date / (KittiDate(options_.start_time_ns) + "_drive_0001_sync"));
  for (const char* file :
       {"calib_cam_to_cam.txt", "calib_imu_to_velo.txt", "calib_velo_to_cam.txt"}) {
    EXPECT_TRUE(std::filesystem::is_regular_file(date / file)) << file;
  }
  for (const char* file :
       {"image_00/data/0000000005.png", "image_00/timestamps.txt", "oxts/data/0000000005.txt",
        "oxts/timestamps.txt", "oxts/dataformat.txt", "velodyne_points/data/0000000005.bin",
        "velodyne_points/timestamps.txt", "velodyne_points/timestamps_start.txt",
        "velodyne_points/timestamps_end.txt", "gt_mesh.ply"}) {
    EXPECT_TRUE(std::filesystem::is_regular_file(summary_.drive_dir / file)) << file;
  }
  EXPECT_FALSE(std::filesystem::exists(summary_.drive_dir / "image_00/data/0000000006.png"));
}

TEST_F(SimDriveTest, ReaderPosesReproduceTheRendererProjections) {
  const KittiRawDrive drive = KittiRawDrive::Open(summary_.drive_dir);
  ASSERT_EQ(drive.NumFrames(), 6u);
  Simulator sim(options_);
  TriangleMesh scene;  // the renderer's own (double) vertices, in gt_mesh.ply order
  sim.SetTileCallback([&scene](const SceneTile& tile) {
    for (const auto& v : tile.mesh.vertices) scene.vertices.push_back(v);
  });
  const TriangleMesh gt = ReadPlyFile(summary_.drive_dir / "gt_mesh.ply");
  const PinholeIntrinsics& k = drive.Intrinsics();
  EXPECT_EQ(k.fx, sim.GetRig().intrinsics.fx);
  EXPECT_EQ(k.cx, sim.GetRig().intrinsics.cx);
  EXPECT_EQ(k.width, 1242);
  EXPECT_NEAR(drive.Origin().latitude_deg, sim.WorldOrigin().latitude_deg, 1e-12);

  double worst = 0.0;
  std::size_t checked = 0;
  for (std::size_t i = 0; i < drive.NumFrames(); ++i) {
    sim.PrepareFrame(static_cast<int>(i));
    ASSERT_LE(scene.vertices.size(), gt.vertices.size());
    EXPECT_EQ(drive.FrameTime(i), sim.FrameTime(static_cast<int>(i)));
    const Rigid3d reader_camera_from_world = drive.WorldFromCamera(i).inverse();
    const Rigid3d render_camera_from_world = sim.WorldFromCamera().inverse();
    for (std::size_t v = 0; v < scene.vertices.size(); ++v) {
      const Eigen::Vector3d in_render = render_camera_from_world * scene.vertices[v];
      if (in_render.z() < 2.0) continue;  // float PLY coordinates: 0.01 px needs >= 2 m depth
      const auto rendered = k.Project(in_render);
      if (!rendered || !k.Contains(*rendered)) continue;
      const auto read = k.Project(reader_camera_from_world * gt.vertices[v]);
      ASSERT_TRUE(read.has_value());
      worst = std::max(worst, (*read - *rendered).norm());
      ++checked;
    }
    // The images the reader loads are the renderer's.
    const GrayImage loaded = drive.LoadImage(i);
    const GrayImage rendered = sim.RenderImage();
    EXPECT_EQ(loaded.pixels, rendered.pixels) << "frame " << i;
    // Records as written.
    const OxtsRecord& record = drive.OxtsRecords()[i];
    EXPECT_EQ(record.lat_deg, sim.WrittenRecord().lat_deg);
    EXPECT_EQ(record.yaw, sim.WrittenRecord().yaw);
  }
  EXPECT_EQ(scene.vertices.size(), gt.vertices.size());
  EXPECT_GT(checked, 10000u);
  EXPECT_LT(worst, 0.01) << "max reprojection difference, px";
  RecordProperty("max_reprojection_px", std::to_string(worst));
}

TEST_F(SimDriveTest, VelodynePointsLieOnTheGroundTruthMesh) {
  const KittiRawDrive drive = KittiRawDrive::Open(summary_.drive_dir);
  const TriangleMesh gt = ReadPlyFile(summary_.drive_dir / "gt_mesh.ply");
  const TriangleGrid grid(gt);
  for (const std::size_t i : {std::size_t{0}, std::size_t{5}}) {
    const VelodyneScan scan = drive.LoadVelodyne(i);
    ASSERT_GT(scan.points_in_velodyne.size(), 15000u);
    const Rigid3d world_from_velodyne = drive.WorldFromVelodyne(i);
    double worst = 0.0;
    int far = 0;
    for (std::size_t p = 0; p < scan.points_in_velodyne.size(); p += 13) {
      const Eigen::Vector3d q = scan.points_in_velodyne[p].cast<double>();
      far += q.norm() > 40.0;
      worst = std::max(worst, grid.Distance(world_from_velodyne * q));
      EXPECT_GE(scan.reflectance[p], 0.0f);
      EXPECT_LE(scan.reflectance[p], 1.0f);
    }
    EXPECT_GT(far, 10);  // the scan reaches down the street
    // The world-frame copy of the scan is the same points.
    char name[32];
    std::snprintf(name, sizeof(name), "%010zu.ply", i);
    const TriangleMesh cloud =
        ReadPlyFile(summary_.drive_dir / "velodyne_points" / "world_ply" / name);
    ASSERT_EQ(cloud.vertices.size(), scan.points_in_velodyne.size());
    for (std::size_t p = 0; p < cloud.vertices.size(); p += 97) {
      EXPECT_LT(
          (cloud.vertices[p] - world_from_velodyne * scan.points_in_velodyne[p].cast<double>())
              .norm(),
          1e-4);
    }
    EXPECT_LT(worst, 1e-3) << "frame " << i;
  }
}

}  // namespace
}  // namespace edgecarve::sim
