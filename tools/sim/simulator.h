// The synthetic urban drive: scene streaming, vehicle motion, camera and
// lidar simulation, and the KITTI raw output.
//
// Single-threaded; frames are produced in increasing order. The scene is a
// window of tiles around the vehicle (lidar range behind, view range
// ahead); tiles behind are dropped, so memory does not grow with the drive.
//
// Poses: the camera image of frame k is rendered from exactly the pose the
// KITTI reader computes from the written OXTS record k and calibration:
//   world_from_camera = world_from_imu * inv(velo_from_imu) * inv(cam0_from_velo) * inv(R_rect_00)
// (with pose noise enabled the OXTS files deviate, the images stay exact).
#pragma once

#include <deque>
#include <filesystem>
#include <functional>
#include <memory>
#include <vector>

#include "core/common/geo.h"
#include "core/common/image.h"
#include "core/common/pose.h"
#include "drivers/replay/oxts.h"
#include "tools/sim/lidar.h"
#include "tools/sim/path.h"
#include "tools/sim/renderer.h"
#include "tools/sim/rig.h"
#include "tools/sim/sim_options.h"
#include "tools/sim/tile_generator.h"
#include "tools/sim/traffic.h"
#include "tools/sim/trajectory.h"

namespace edgecarve::sim {

class Simulator {
 public:
  // Requires options.Check() to be empty (throws std::invalid_argument).
  explicit Simulator(const SimOptions& options);

  const SimOptions& Options() const { return options_; }
  const Rig& GetRig() const { return rig_; }
  int NumFrames() const { return options_.frames; }
  TimestampNs FrameTime(int k) const;
  // The reader's world frame anchor (first OXTS record).
  GeoOrigin WorldOrigin() const { return trajectory_->ReaderOrigin(); }
  Trajectory& GetTrajectory() { return *trajectory_; }

  // Called with every static tile as it is generated, in order (gt_mesh.ply).
  void SetTileCallback(std::function<void(const SceneTile&)> callback) {
    on_tile_ = std::move(callback);
  }

  // Moves to frame k (k >= the previous frame): streams tiles, computes the
  // records and poses.
  void PrepareFrame(int k);
  const OxtsRecord& TrueRecord() const { return true_record_; }
  const OxtsRecord& WrittenRecord() const { return written_record_; }
  const Rigid3d& WorldFromCamera() const { return world_from_camera_; }
  const Rigid3d& WorldFromVelodyne() const { return world_from_velodyne_; }

  // The grey image of the prepared frame (exposure, blur, noise applied).
  GrayImage RenderImage();
  // The instantaneous lidar scan of the prepared frame, in the Velodyne frame.
  void ScanLidar(std::vector<LidarPoint>* points);

  const std::deque<SceneTile>& Tiles() const { return tiles_; }
  // The oncoming car (mover 0) in the world frame at the prepared frame time
  // (empty if there are no movers).
  const SceneMesh& MovingCar() const { return traffic_ ? traffic_->World(0) : no_car_; }
  // The movers (null without --moving-car or --traffic), placed at the
  // prepared frame time.
  const Traffic* GetTraffic() const { return traffic_.get(); }
  const Renderer& GetRenderer() const { return *renderer_; }
  // Meshes handed to the renderer by the last RenderImage: tiles in order,
  // then the present movers.
  const std::vector<const SceneMesh*>& RenderedMeshes() const { return render_meshes_; }

 private:
  void StreamTiles(double s);
  void PlaceMovers(double tau);
  Rigid3d CameraPoseAt(double tau);

  SimOptions options_;
  Rig rig_;
  Path path_;
  std::unique_ptr<Trajectory> trajectory_;
  std::unique_ptr<TileGenerator> generator_;
  std::unique_ptr<Renderer> renderer_;
  std::deque<SceneTile> tiles_;
  std::deque<Bvh> bvhs_;
  std::function<void(const SceneTile&)> on_tile_;
  std::unique_ptr<Traffic> traffic_;
  SceneMesh no_car_;
  int frame_ = -1;
  double tau_ = 0.0;
  OxtsRecord true_record_, written_record_;
  Rigid3d world_from_camera_ = Rigid3d::Identity();
  Rigid3d world_from_velodyne_ = Rigid3d::Identity();
  std::vector<float> radiance_;
  std::vector<const SceneMesh*> render_meshes_;
  std::vector<float> tone_lut_;  // grey level of radiance i / kToneScale
  double gain_phase_[2] = {0, 0};
};

struct DriveSummary {
  std::filesystem::path drive_dir;
  int frames = 0;
  std::uint64_t lidar_points = 0;
  std::uint64_t gt_vertices = 0, gt_triangles = 0;
  double render_seconds = 0, lidar_seconds = 0, write_seconds = 0, total_seconds = 0;
};

// Simulates and writes a whole drive under `root` (KITTI raw layout).
// Throws std::invalid_argument for bad options, InputError for I/O failures.
DriveSummary WriteDrive(const SimOptions& options, const std::filesystem::path& root);

}  // namespace edgecarve::sim
