#include "tools/sim/simulator.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/common/time.h"
#include "tools/sim/gt_mesh_writer.h"
#include "tools/sim/kitti_writer.h"
#include "tools/sim/materials.h"
#include "tools/sim/objects.h"
#include "tools/sim/random.h"

namespace edgecarve::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kAheadM = 220.0;         // scene kept ahead of the vehicle, m
constexpr double kBehindNoLidarM = 20.0;  // scene kept behind without lidar, m
// The scene starts this far behind the start whatever the options, so that
// a seed gives the same street with and without lidar or any lidar range
// (tiles outside the kept window are generated and dropped at once).
constexpr double kSceneStartBehindM = 310.0;
constexpr int kToneSteps = 16384;
constexpr double kToneMax = 1.6;  // radiance range of the tone table (1 and above -> 255)
constexpr double kGamma = 1.0 / 2.2;

const SimOptions& Checked(const SimOptions& options) {
  if (const std::string why = options.Check(); !why.empty()) throw std::invalid_argument(why);
  return options;
}

double BehindM(const SimOptions& options) {
  return options.lidar ? options.lidar_max_range_m + 10.0 : kBehindNoLidarM;
}

}  // namespace

Simulator::Simulator(const SimOptions& options)
    : options_(Checked(options)),
      rig_(MakeRig(options.intrinsics, options.camera_height_m)),
      path_(options.path, options.seed, options.initial_heading_deg * kPi / 180.0,
            options.turn_radius_m) {
  trajectory_ = std::make_unique<Trajectory>(options_, &path_, rig_.imu_height_m);
  const int first_index =
      static_cast<int>(std::floor(-kSceneStartBehindM / options_.tile_length_m));
  generator_ = std::make_unique<TileGenerator>(&path_, options_.seed, options_.tile_length_m,
                                               -rig_.imu_height_m, first_index);
  renderer_ = std::make_unique<Renderer>(rig_.intrinsics, options_.supersampling);
  if (options_.moving_car || options_.traffic) {
    traffic_ = std::make_unique<Traffic>(options_.seed, !options_.traffic, -rig_.imu_height_m,
                                         options_.speed_mps);
  }
  tone_lut_.resize(kToneSteps);
  for (int i = 0; i < kToneSteps; ++i) {
    const double radiance = i * kToneMax / (kToneSteps - 1);
    tone_lut_[i] = static_cast<float>(255.0 * std::pow(std::min(1.0, radiance), kGamma));
  }
  Rng rng(HashCombine(options_.seed, 0x6a1));
  gain_phase_[0] = rng.Uniform(0.0, 2.0 * kPi);
  gain_phase_[1] = rng.Uniform(0.0, 2.0 * kPi);
}

TimestampNs Simulator::FrameTime(int k) const {
  return options_.start_time_ns + static_cast<TimestampNs>(k) * options_.FramePeriodNs();
}

void Simulator::StreamTiles(double s) {
  const double behind = BehindM(options_);
  while (tiles_.empty() || tiles_.back().s_end < s + kAheadM) {
    tiles_.emplace_back();
    generator_->Next(&tiles_.back());
    if (tiles_.back().s_end < s - behind) {
      tiles_.pop_back();
      continue;
    }
    bvhs_.emplace_back();
    if (options_.lidar) bvhs_.back().Build(tiles_.back().mesh);
    if (on_tile_) on_tile_(tiles_.back());
  }
  while (tiles_.front().s_end < s - behind) {
    tiles_.pop_front();
    bvhs_.pop_front();
  }
  path_.DropBefore(s - behind - 100.0);
}

void Simulator::PrepareFrame(int k) {
  if (k < frame_) throw std::invalid_argument("frames must be prepared in increasing order");
  frame_ = k;
  const TimestampNs t = FrameTime(k);
  tau_ = NanosToSeconds(t - options_.start_time_ns);
  StreamTiles(trajectory_->ArcLength(tau_));
  true_record_ = trajectory_->TrueRecord(tau_, t);
  written_record_ = trajectory_->NoisyRecord(true_record_, k, tau_);
  // The reader's chain, from the record exactly as printed.
  const Rigid3d world_from_imu = trajectory_->ReaderWorldFromImu(true_record_);
  world_from_camera_ = world_from_imu * rig_.ImuFromCamera();
  world_from_velodyne_ = world_from_imu * rig_.ImuFromVelodyne();
  if (traffic_) PlaceMovers(tau_);
}

void Simulator::PlaceMovers(double tau) {
  traffic_->Place(path_, tau, trajectory_->ArcLength(tau), options_.lidar);
}

Rigid3d Simulator::CameraPoseAt(double tau) {
  return trajectory_->WorldFromImu(tau) * rig_.ImuFromCamera();
}

GrayImage Simulator::RenderImage() {
  const int w = rig_.intrinsics.width, h = rig_.intrinsics.height;
  radiance_.assign(static_cast<std::size_t>(w) * h, 0.0f);
  const int samples = options_.motion_blur_samples;
  for (int i = 0; i < samples; ++i) {
    Rigid3d pose = world_from_camera_;
    if (samples > 1) {
      const double dt = options_.exposure_time_s * ((i + 0.5) / samples - 0.5);
      pose = CameraPoseAt(tau_ + dt);
      if (traffic_) PlaceMovers(tau_ + dt);
    }
    render_meshes_.clear();
    for (const SceneTile& tile : tiles_) render_meshes_.push_back(&tile.mesh);
    if (traffic_) {
      for (std::size_t m = 0; m < traffic_->size(); ++m) {
        if (traffic_->Present(m)) render_meshes_.push_back(&traffic_->World(m));
      }
    }
    renderer_->Render(render_meshes_, pose, 1.0f / samples, &radiance_);
  }
  if (samples > 1 && traffic_) PlaceMovers(tau_);

  // Sensor: slow exposure (gain) changes, gamma, read noise.
  const double ev = options_.exposure_variation;
  const double gain = 1.0 + ev * (0.65 * std::sin(2.0 * kPi * tau_ / 7.3 + gain_phase_[0]) +
                                  0.35 * std::sin(2.0 * kPi * tau_ / 2.9 + gain_phase_[1]));
  const auto scale = static_cast<float>(gain * (kToneSteps - 1) / kToneMax);
  const auto sigma = static_cast<float>(options_.sensor_noise_dn);
  Rng rng(HashCombine(options_.seed, 0xA000000ull + static_cast<std::uint64_t>(frame_)));
  GrayImage image(w, h);
  for (std::size_t i = 0; i < radiance_.size(); ++i) {
    const int index = std::min(kToneSteps - 1, static_cast<int>(radiance_[i] * scale));
    float dn = tone_lut_[std::max(0, index)];
    if (sigma > 0.0f) {
      // Sum of four uniforms (Irwin-Hall), scaled to unit variance: close
      // enough to Gaussian read noise and four times cheaper than Box-Muller.
      const std::uint64_t r = rng.Next();
      const float sum = static_cast<float>((r & 0xffff) + ((r >> 16) & 0xffff) +
                                           ((r >> 32) & 0xffff) + (r >> 48)) *
                        (1.0f / 65536.0f);
      dn += sigma * (sum - 2.0f) * 1.7320508f;
    }
    image.pixels[i] = static_cast<std::uint8_t>(std::clamp(dn, 0.0f, 255.0f) + 0.5f);
  }
  return image;
}

void Simulator::ScanLidar(std::vector<LidarPoint>* points) {
  std::vector<LidarTarget> targets;
  for (std::size_t i = 0; i < tiles_.size(); ++i) targets.push_back({&tiles_[i].mesh, &bvhs_[i]});
  if (traffic_) {
    for (std::size_t m = 0; m < traffic_->size(); ++m) {
      if (traffic_->Present(m)) targets.push_back({&traffic_->World(m), &traffic_->WorldBvh(m)});
    }
  }
  LidarOptions lidar;
  lidar.azimuth_steps = options_.lidar_azimuth_steps;
  lidar.max_range_m = options_.lidar_max_range_m;
  sim::ScanLidar(lidar, targets, world_from_velodyne_, points);
}

DriveSummary WriteDrive(const SimOptions& options, const std::filesystem::path& root) {
  if (const std::string why = options.Check(); !why.empty()) throw std::invalid_argument(why);
  const TimestampNs start = MonotonicNowNs();
  DriveSummary summary;
  Simulator sim(options);
  KittiWriter writer(root, options.start_time_ns, options.drive_number, sim.GetRig(),
                     options.images, options.lidar);
  summary.drive_dir = writer.DriveDir();
  std::unique_ptr<GtMeshWriter> gt;
  if (options.gt_mesh) {
    PlyMetadata metadata;
    metadata.origin = sim.WorldOrigin();
    metadata.frame = "enu";
    metadata.time_ns = options.start_time_ns;
    metadata.extra_comments = {"edgecarve-sim static scene ground truth, seed " +
                               std::to_string(options.seed)};
    gt = std::make_unique<GtMeshWriter>(writer.DriveDir() / "gt_mesh.ply", metadata);
    sim.SetTileCallback([&gt](const SceneTile& tile) { gt->Add(tile.mesh); });
  }
  std::unique_ptr<MoversWriter> movers;
  if (sim.GetTraffic() != nullptr) {
    movers = std::make_unique<MoversWriter>(writer.DriveDir() / "movers.txt");
  }
  std::vector<LidarPoint> points;
  for (int k = 0; k < options.frames; ++k) {
    sim.PrepareFrame(k);
    const TimestampNs t = sim.FrameTime(k);
    if (movers) movers->Add(k, t, sim.GetTraffic()->Boxes());
    if (options.images) {
      const TimestampNs t0 = MonotonicNowNs();
      const GrayImage image = sim.RenderImage();
      const TimestampNs t1 = MonotonicNowNs();
      writer.WriteImage(k, t, image, options.png_compression);
      summary.render_seconds += NanosToSeconds(t1 - t0);
      summary.write_seconds += NanosToSeconds(MonotonicNowNs() - t1);
    }
    writer.WriteOxts(k, t, sim.WrittenRecord());
    if (options.lidar) {
      const TimestampNs t0 = MonotonicNowNs();
      sim.ScanLidar(&points);
      const TimestampNs t1 = MonotonicNowNs();
      writer.WriteVelodyne(k, t, points);
      if (options.lidar_world_ply) {
        PlyMetadata metadata;
        metadata.origin = sim.WorldOrigin();
        metadata.time_ns = t;
        metadata.sequence = static_cast<std::uint64_t>(k);
        metadata.extra_comments = {"edgecarve-sim lidar scan in the world frame"};
        writer.WriteVelodyneWorldPly(k, points, sim.WorldFromVelodyne(), metadata);
      }
      summary.lidar_seconds += NanosToSeconds(t1 - t0);
      summary.write_seconds += NanosToSeconds(MonotonicNowNs() - t1);
      summary.lidar_points += points.size();
    }
    ++summary.frames;
  }
  if (gt) {
    gt->Finish();
    summary.gt_vertices = gt->NumVertices();
    summary.gt_triangles = gt->NumTriangles();
  }
  if (movers) movers->Finish();
  writer.Finish();
  summary.total_seconds = NanosToSeconds(MonotonicNowNs() - start);
  return summary;
}

}  // namespace edgecarve::sim
