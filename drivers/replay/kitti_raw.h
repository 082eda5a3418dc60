// Reader of a KITTI raw drive (the "_sync" layout) and its pose chain.
//
// Layout: <date>/calib_{cam_to_cam,imu_to_velo,velo_to_cam}.txt and
// <date>/<date>_drive_NNNN_sync/{image_0X/, oxts/, velodyne_points/}. The
// calibration files are looked up in the drive folder first, then its parent.
//
// World frame: local ENU metres (x east, y north, z up) with
// GeographicLib::LocalCartesian anchored at the first OXTS record of the
// drive (its lat, lon, alt: Origin()).
// Pose chain, for frame time t:
//   world_from_imu(t)  OXTS records, R = Rz(yaw) Ry(pitch) Rx(roll),
//                      t = ENU(lat, lon, alt), interpolated at t between the
//                      two records around it (linear + slerp)
//   imu_from_velo      inverse of calib_imu_to_velo (R, T)
//   velo_from_cam      inverse of calib_velo_to_cam (R, T)
//   cam_from_rect      inverse of R_rect_00 (rectifying rotation)
//   world_from_camera = world_from_imu * imu_from_velo * velo_from_cam * cam_from_rect
// where "camera" is the rectified camera of the chosen image folder, with
// intrinsics from P_rect_0X (fx = P(0,0), fy = P(1,1), cx = P(0,2), cy =
// P(1,2); for X != 0 the baseline P(0,3)/fx is folded into the pose).
//
// Errors: Open() throws InputError naming the file and line for a missing
// calibration key, a truncated or non-numeric OXTS record or timestamp, or
// timestamps going backwards. Per-frame loads throw InputError for a missing
// or corrupt PNG or Velodyne file; a replay catches, counts and skips.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/common/camera.h"
#include "core/common/geo.h"
#include "core/common/image.h"
#include "core/common/pose.h"
#include "drivers/replay/oxts.h"

namespace edgecarve {

struct KittiRawOptions {
  int camera_index = 0;  // image_0X; 0 = left grey camera
  // How a frame's pose is found: interpolate OXTS at the frame timestamp
  // (true) or take OXTS record k for frame k (false, the devkit's choice).
  bool interpolate_poses = true;
  // Largest OXTS gap a frame pose may be interpolated across, ns. Frames in a
  // larger gap have no pose (WorldFromCameraChecked returns nullopt).
  DurationNs max_pose_gap_ns = 250 * kNanosPerMilli;
  // Strict by default: a malformed OXTS record fails Open(). A replay sets
  // this to skip such records (each listed in SkippedOxtsRecords()).
  bool skip_bad_oxts_records = false;

  void Check() const;  // throws OptionError
};

struct VelodyneScan {
  std::vector<Eigen::Vector3f> points_in_velodyne;  // metres
  std::vector<float> reflectance;
};

class KittiRawDrive {
 public:
  // Throws InputError (file:line) when the layout or any index file is bad.
  static KittiRawDrive Open(const std::filesystem::path& drive_dir,
                            const KittiRawOptions& options = {});

  const std::filesystem::path& DriveDir() const { return drive_dir_; }
  // Frames with an image file present (the sample ships 51 of 447).
  std::size_t NumFrames() const { return frame_indices_.size(); }
  // File index (the NNNNNNNNNN of the PNG) of frame i.
  std::size_t FileIndex(std::size_t i) const { return frame_indices_[i]; }
  TimestampNs FrameTime(std::size_t i) const;
  const PinholeIntrinsics& Intrinsics() const { return intrinsics_; }
  const GeoOrigin& Origin() const { return origin_; }

  Rigid3d WorldFromCamera(std::size_t i) const;
  Rigid3d WorldFromImuAt(TimestampNs t) const;
  // As above, but nullopt when t falls in an OXTS gap above max_pose_gap_ns.
  std::optional<Rigid3d> WorldFromCameraChecked(std::size_t i) const;
  std::optional<Rigid3d> WorldFromImuChecked(TimestampNs t) const;
  TimestampNs VelodyneTime(std::size_t i) const;
  const Rigid3d& ImuFromCamera() const { return imu_from_camera_; }
  const Rigid3d& ImuFromVelodyne() const { return imu_from_velodyne_; }
  // Pose of the Velodyne at its scan time (timestamps.txt of velodyne_points,
  // else the frame time): the instant the sensor faces forward.
  Rigid3d WorldFromVelodyne(std::size_t i) const;
  // When the Velodyne measured a point of scan i. The HDL-64E spins
  // clockwise seen from above, one revolution per (timestamps_end -
  // timestamps_start), facing +x at the scan time; a scan whose start and end
  // times are equal (or unknown) is taken as instantaneous.
  TimestampNs VelodynePointTime(std::size_t i, const Eigen::Vector3f& point_in_velodyne) const;
  // The scan's points in the world frame, each through the pose at its own
  // measurement time: raw KITTI scans are not motion-compensated, and at
  // 11 m/s a point at the image border moves 12 cm during the sweep.
  std::vector<Eigen::Vector3d> VelodynePointsInWorld(std::size_t i, const VelodyneScan& scan) const;

  // All OXTS records and their world_from_imu poses, in time order.
  const std::vector<OxtsRecord>& OxtsRecords() const { return oxts_; }
  const std::vector<StampedPose>& ImuPoses() const { return imu_poses_; }
  // "file:line: reason" of every record skipped under skip_bad_oxts_records.
  const std::vector<std::string>& SkippedOxtsRecords() const { return skipped_oxts_records_; }

  std::filesystem::path ImagePath(std::size_t i) const;
  std::filesystem::path VelodynePath(std::size_t i) const;
  GrayImage LoadImage(std::size_t i) const;        // throws InputError
  VelodyneScan LoadVelodyne(std::size_t i) const;  // throws InputError

 private:
  KittiRawDrive() = default;

  std::filesystem::path drive_dir_;
  std::string image_folder_;
  KittiRawOptions options_;
  PinholeIntrinsics intrinsics_;
  GeoOrigin origin_;
  Rigid3d imu_from_camera_ = Rigid3d::Identity();
  Rigid3d imu_from_velodyne_ = Rigid3d::Identity();
  std::vector<std::size_t> frame_indices_;
  std::vector<TimestampNs> image_times_;      // per file index
  std::vector<TimestampNs> velodyne_times_;   // per file index, may be empty
  std::vector<DurationNs> velodyne_periods_;  // per file index, may be empty
  std::vector<OxtsRecord> oxts_;
  std::vector<StampedPose> imu_poses_;  // world_from_imu in StampedPose::world_from_camera
  std::vector<std::string> skipped_oxts_records_;
};

}  // namespace edgecarve
