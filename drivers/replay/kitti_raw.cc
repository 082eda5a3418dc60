#include "drivers/replay/kitti_raw.h"

#include <GeographicLib/LocalCartesian.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "core/common/error.h"
#include "core/common/options.h"
#include "drivers/replay/key_value_file.h"
#include "drivers/replay/kitti_odometry.h"
#include "drivers/replay/timestamps_file.h"

namespace edgecarve {
namespace fs = std::filesystem;
namespace {

std::string TenDigits(std::size_t index) {
  char name[32];
  std::snprintf(name, sizeof name, "%010zu", index);
  return name;
}

// File indices of the "NNNNNNNNNN.<ext>" files in a folder, ascending.
std::vector<std::size_t> ListIndexedFiles(const fs::path& folder, const std::string& extension) {
  std::error_code error;
  fs::directory_iterator it(folder, error);
  if (error) throw InputError(folder.string(), "cannot list folder: " + error.message());
  std::vector<std::size_t> indices;
  for (const auto& entry : it) {
    const fs::path& p = entry.path();
    const std::string stem = p.stem().string();
    if (p.extension() != extension || stem.size() != 10 ||
        stem.find_first_not_of("0123456789") != std::string::npos) {
      continue;
    }
    indices.push_back(static_cast<std::size_t>(std::stoull(stem)));
  }
  std::sort(indices.begin(), indices.end());
  return indices;
}

Rigid3d RigidFrom(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation) {
  Rigid3d t = Rigid3d::Identity();
  t.linear() = rotation;
  t.translation() = translation;
  return t;
}

// Rotations in calibration files are printed to 7 digits; re-orthonormalise
// so the chain stays a rigid transform.
Eigen::Matrix3d Orthonormalised(const Eigen::Matrix3d& m) {
  return Eigen::Quaterniond(m).normalized().toRotationMatrix();
}

fs::path FindCalibrationDir(const fs::path& drive_dir) {
  if (fs::exists(drive_dir / "calib_cam_to_cam.txt")) return drive_dir;
  if (fs::exists(drive_dir.parent_path() / "calib_cam_to_cam.txt")) return drive_dir.parent_path();
  throw InputError(drive_dir.string(),
                   "no calib_cam_to_cam.txt in the drive folder or its parent (KITTI raw layout)");
}

}  // namespace

void KittiRawOptions::Check() const {
  if (camera_index < 0 || camera_index > 3)
    throw BadOption("camera_index", camera_index, "must be 0..3");
  if (max_pose_gap_ns <= 0) throw BadOption("max_pose_gap_ns", max_pose_gap_ns, "must be positive");
}

KittiRawDrive KittiRawDrive::Open(const fs::path& drive_dir, const KittiRawOptions& options) {
  options.Check();
  if (!fs::is_directory(drive_dir)) throw InputError(drive_dir.string(), "not a directory");
  KittiRawDrive drive;
  drive.drive_dir_ = drive_dir;
  drive.options_ = options;
  drive.image_folder_ = "image_0" + std::to_string(options.camera_index);

  // Calibration: the rectified camera X and the IMU -> Velodyne -> camera 0 chain.
  const fs::path calib_dir = FindCalibrationDir(drive_dir);
  const auto cam_to_cam = KeyValueFile::Read(calib_dir / "calib_cam_to_cam.txt");
  const auto imu_to_velo = KeyValueFile::Read(calib_dir / "calib_imu_to_velo.txt");
  const auto velo_to_cam = KeyValueFile::Read(calib_dir / "calib_velo_to_cam.txt");
  const std::string x = "0" + std::to_string(options.camera_index);
  const Eigen::Matrix<double, 3, 4> p_rect = cam_to_cam.Matrix3x4("P_rect_" + x);
  const auto size = cam_to_cam.Numbers("S_rect_" + x, 2);
  drive.intrinsics_ = PinholeIntrinsics{p_rect(0, 0),
                                        p_rect(1, 1),
                                        p_rect(0, 2),
                                        p_rect(1, 2),
                                        static_cast<int>(size[0]),
                                        static_cast<int>(size[1])};
  if (const std::string problem = CheckMessage(drive.intrinsics_); !problem.empty()) {
    throw InputError((calib_dir / "calib_cam_to_cam.txt").string(), "P_rect_" + x + ": " + problem);
  }
  // P_rect_0X = K [I | b]: camera X sits at -b/f in the rectified camera-0 frame.
  const Eigen::Vector3d rect_x_in_rect0(-p_rect(0, 3) / p_rect(0, 0), -p_rect(1, 3) / p_rect(1, 1),
                                        -p_rect(2, 3));
  const Rigid3d rect0_from_rectx = RigidFrom(Eigen::Matrix3d::Identity(), rect_x_in_rect0);
  const Rigid3d rect0_from_cam0 =
      RigidFrom(Orthonormalised(cam_to_cam.Matrix3("R_rect_00")), Eigen::Vector3d::Zero());
  const Rigid3d velo_from_imu =
      RigidFrom(Orthonormalised(imu_to_velo.Matrix3("R")), imu_to_velo.Vector3("T"));
  const Rigid3d cam0_from_velo =
      RigidFrom(Orthonormalised(velo_to_cam.Matrix3("R")), velo_to_cam.Vector3("T"));
  drive.imu_from_velodyne_ = velo_from_imu.inverse();
  drive.imu_from_camera_ = drive.imu_from_velodyne_ * cam0_from_velo.inverse() *
                           rect0_from_cam0.inverse() * rect0_from_rectx;

  // Images and their timestamps.
  const fs::path image_dir = drive_dir / drive.image_folder_;
  drive.frame_indices_ = ListIndexedFiles(image_dir / "data", ".png");
  if (drive.frame_indices_.empty()) {
    throw InputError((image_dir / "data").string(), "no NNNNNNNNNN.png images");
  }
  drive.image_times_ = ReadTimestampsFile(image_dir / "timestamps.txt");
  if (drive.image_times_.size() <= drive.frame_indices_.back()) {
    throw InputError((image_dir / "timestamps.txt").string(),
                     "has " + std::to_string(drive.image_times_.size()) + " lines but image " +
                         TenDigits(drive.frame_indices_.back()) + " exists");
  }
  const fs::path velo_times = drive_dir / "velodyne_points" / "timestamps.txt";
  if (fs::exists(velo_times)) drive.velodyne_times_ = ReadTimestampsFile(velo_times);
  const fs::path velo_start = drive_dir / "velodyne_points" / "timestamps_start.txt";
  const fs::path velo_end = drive_dir / "velodyne_points" / "timestamps_end.txt";
  if (fs::exists(velo_start) && fs::exists(velo_end)) {
    const auto starts = ReadTimestampsFile(velo_start);
    const auto ends = ReadTimestampsFile(velo_end);
    for (std::size_t k = 0; k < starts.size() && k < ends.size(); ++k) {
      drive.velodyne_periods_.push_back(std::max<DurationNs>(ends[k] - starts[k], 0));
    }
  }

  // OXTS records and world_from_imu, ENU anchored at the first good record.
  const fs::path oxts_dir = drive_dir / "oxts";
  const auto oxts_times = ReadTimestampsFile(oxts_dir / "timestamps.txt");
  GeographicLib::LocalCartesian enu;
  for (std::size_t k = 0; k < oxts_times.size(); ++k) {
    const fs::path record_path = oxts_dir / "data" / (TenDigits(k) + ".txt");
    try {
      std::ifstream in(record_path);
      if (!in) throw InputError(record_path.string(), "cannot open: " + ErrnoText(errno));
      std::string line;
      if (!std::getline(in, line)) throw InputError(FileLine(record_path.string(), 1), "empty");
      OxtsRecord record = ParseOxtsLine(line, FileLine(record_path.string(), 1));
      record.time_ns = oxts_times[k];
      if (drive.oxts_.empty()) {
        drive.origin_ = GeoOrigin{record.lat_deg, record.lon_deg, record.alt_m, true};
        enu.Reset(record.lat_deg, record.lon_deg, record.alt_m);
      }
      Eigen::Vector3d position;
      enu.Forward(record.lat_deg, record.lon_deg, record.alt_m, position.x(), position.y(),
                  position.z());
      StampedPose pose;
      pose.time_ns = record.time_ns;
      pose.world_from_camera =
          RigidFrom(RotationFromRollPitchYaw(record.roll, record.pitch, record.yaw), position);
      drive.oxts_.push_back(record);
      drive.imu_poses_.push_back(pose);
    } catch (const InputError& error) {
      if (!options.skip_bad_oxts_records) throw;
      drive.skipped_oxts_records_.push_back(error.what());
    }
  }
  if (drive.imu_poses_.size() < 2) {
    throw InputError(oxts_dir.string(), "fewer than two usable OXTS records");
  }
  return drive;
}

TimestampNs KittiRawDrive::FrameTime(std::size_t i) const {
  return image_times_[frame_indices_[i]];
}

Rigid3d KittiRawDrive::WorldFromImuAt(TimestampNs t) const {
  if (!options_.interpolate_poses) {
    // Nearest record in time.
    const auto it =
        std::lower_bound(imu_poses_.begin(), imu_poses_.end(), t,
                         [](const StampedPose& p, TimestampNs v) { return p.time_ns < v; });
    if (it == imu_poses_.end()) return imu_poses_.back().world_from_camera;
    if (it == imu_poses_.begin()) return it->world_from_camera;
    const auto before = std::prev(it);
    return (t - before->time_ns <= it->time_ns - t) ? before->world_from_camera
                                                    : it->world_from_camera;
  }
  auto upper = std::upper_bound(imu_poses_.begin(), imu_poses_.end(), t,
                                [](TimestampNs v, const StampedPose& p) { return v < p.time_ns; });
  // Clamp to the first or last pair so times just outside extrapolate.
  if (upper == imu_poses_.begin()) ++upper;
  if (upper == imu_poses_.end()) --upper;
  return InterpolatePose(*std::prev(upper), *upper, t);
}

std::optional<Rigid3d> KittiRawDrive::WorldFromImuChecked(TimestampNs t) const {
  const auto upper =
      std::upper_bound(imu_poses_.begin(), imu_poses_.end(), t,
                       [](TimestampNs v, const StampedPose& p) { return v < p.time_ns; });
  bool covered = false;
  if (upper == imu_poses_.begin()) {
    covered = upper->time_ns - t <= options_.max_pose_gap_ns;  // short extrapolation
  } else if (upper == imu_poses_.end()) {
    covered = t - imu_poses_.back().time_ns <= options_.max_pose_gap_ns;
  } else {
    const auto before = std::prev(upper);
    covered = before->time_ns == t || upper->time_ns - before->time_ns <= options_.max_pose_gap_ns;
  }
  if (!covered) return std::nullopt;
  return WorldFromImuAt(t);
}

Rigid3d KittiRawDrive::WorldFromCamera(std::size_t i) const {
  if (!options_.interpolate_poses) {
    const std::size_t k = std::min(frame_indices_[i], imu_poses_.size() - 1);
    return imu_poses_[k].world_from_camera * imu_from_camera_;
  }
  return WorldFromImuAt(FrameTime(i)) * imu_from_camera_;
}

std::optional<Rigid3d> KittiRawDrive::WorldFromCameraChecked(std::size_t i) const {
  const auto world_from_imu = WorldFromImuChecked(FrameTime(i));
  if (!world_from_imu) return std::nullopt;
  return options_.interpolate_poses ? *world_from_imu * imu_from_camera_ : WorldFromCamera(i);
}

TimestampNs KittiRawDrive::VelodyneTime(std::size_t i) const {
  const std::size_t k = frame_indices_[i];
  return k < velodyne_times_.size() ? velodyne_times_[k] : FrameTime(i);
}

Rigid3d KittiRawDrive::WorldFromVelodyne(std::size_t i) const {
  if (!options_.interpolate_poses) {
    const std::size_t k = std::min(frame_indices_[i], imu_poses_.size() - 1);
    return imu_poses_[k].world_from_camera * imu_from_velodyne_;
  }
  return WorldFromImuAt(VelodyneTime(i)) * imu_from_velodyne_;
}

TimestampNs KittiRawDrive::VelodynePointTime(std::size_t i, const Eigen::Vector3f& point) const {
  const std::size_t k = frame_indices_[i];
  const DurationNs period = k < velodyne_periods_.size() ? velodyne_periods_[k] : 0;
  // Azimuth decreases with time (clockwise from above); 0 at the scan time.
  const double azimuth = std::atan2(static_cast<double>(point.y()), static_cast<double>(point.x()));
  return VelodyneTime(i) -
         static_cast<DurationNs>(azimuth / (2.0 * M_PI) * static_cast<double>(period));
}

std::vector<Eigen::Vector3d> KittiRawDrive::VelodynePointsInWorld(std::size_t i,
                                                                  const VelodyneScan& scan) const {
  std::vector<Eigen::Vector3d> points;
  points.reserve(scan.points_in_velodyne.size());
  const std::size_t k = frame_indices_[i];
  if (k >= velodyne_periods_.size() || velodyne_periods_[k] == 0) {
    const Rigid3d world_from_velodyne = WorldFromVelodyne(i);
    for (const auto& p : scan.points_in_velodyne)
      points.push_back(world_from_velodyne * p.cast<double>());
    return points;
  }
  // Poses at 1 ms steps over the sweep are exact to well under a millimetre
  // at road speeds, and keep this linear in the scan size.
  constexpr DurationNs kStep = kNanosPerMilli;
  const TimestampNs t0 = VelodyneTime(i) - velodyne_periods_[k];
  std::vector<Rigid3d> table;
  for (TimestampNs t = t0; t <= VelodyneTime(i) + velodyne_periods_[k] + kStep; t += kStep) {
    table.push_back(WorldFromImuAt(t) * imu_from_velodyne_);
  }
  for (const auto& p : scan.points_in_velodyne) {
    const TimestampNs t = VelodynePointTime(i, p);
    const auto slot = static_cast<std::size_t>(std::clamp<TimestampNs>(
        (t - t0 + kStep / 2) / kStep, 0, static_cast<TimestampNs>(table.size()) - 1));
    points.push_back(table[slot] * p.cast<double>());
  }
  return points;
}

fs::path KittiRawDrive::ImagePath(std::size_t i) const {
  return drive_dir_ / image_folder_ / "data" / (TenDigits(frame_indices_[i]) + ".png");
}

fs::path KittiRawDrive::VelodynePath(std::size_t i) const {
  return drive_dir_ / "velodyne_points" / "data" / (TenDigits(frame_indices_[i]) + ".bin");
}

GrayImage KittiRawDrive::LoadImage(std::size_t i) const {
  return LoadGrayImage(ImagePath(i), intrinsics_.width, intrinsics_.height);
}

VelodyneScan KittiRawDrive::LoadVelodyne(std::size_t i) const {
  const fs::path path = VelodynePath(i);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "cannot open: " + ErrnoText(errno));
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  constexpr std::size_t kRecordBytes = 4 * sizeof(float);
  if (bytes.size() % kRecordBytes != 0) {
    throw InputError(path.string(), "size " + std::to_string(bytes.size()) +
                                        " is not a multiple of 16 bytes (x y z reflectance)");
  }
  const std::size_t count = bytes.size() / kRecordBytes;
  VelodyneScan scan;
  scan.points_in_velodyne.reserve(count);
  scan.reflectance.reserve(count);
  for (std::size_t k = 0; k < count; ++k) {
    float record[4];
    std::memcpy(record, bytes.data() + k * kRecordBytes, kRecordBytes);
    if (!std::isfinite(record[0]) || !std::isfinite(record[1]) || !std::isfinite(record[2])) {
      continue;
    }
    scan.points_in_velodyne.emplace_back(record[0], record[1], record[2]);
    scan.reflectance.push_back(record[3]);
  }
  return scan;
}

}  // namespace edgecarve
