// Writes a drive in the KITTI raw "_sync" layout:
//   <root>/<date>/calib_{cam_to_cam,imu_to_velo,velo_to_cam}.txt
//   <root>/<date>/<date>_drive_NNNN_sync/image_00/{data/%010d.png, timestamps.txt}
//                                       /oxts/{data/%010d.txt, timestamps.txt, dataformat.txt}
//                                       /velodyne_points/{data/%010d.bin, timestamps*.txt}
// Index files are streamed line by line, so a long drive needs no memory.
#pragma once

#include <filesystem>
#include <fstream>
#include <vector>

#include "core/common/image.h"
#include "core/common/pose.h"
#include "core/common/time.h"
#include "core/mesh/ply.h"
#include "drivers/replay/oxts.h"
#include "tools/sim/lidar.h"
#include "tools/sim/rig.h"

namespace edgecarve::sim {

class KittiWriter {
 public:
  // Creates the folders and writes the calibration; throws InputError
  // naming the path when it cannot.
  KittiWriter(const std::filesystem::path& root, TimestampNs start_time, int drive_number,
              const Rig& rig, bool images, bool lidar);

  const std::filesystem::path& DriveDir() const { return drive_dir_; }
  void WriteImage(int index, TimestampNs t, const GrayImage& image, int png_compression);
  void WriteOxts(int index, TimestampNs t, const OxtsRecord& record);
  // The scan is instantaneous: start, end and mid-point times are all t.
  void WriteVelodyne(int index, TimestampNs t, const std::vector<LidarPoint>& points);
  // The same scan in the world frame (core/mesh point-cloud PLY with a
  // "reflectance" scalar), for viewers and accuracy checks.
  void WriteVelodyneWorldPly(int index, const std::vector<LidarPoint>& points,
                             const Rigid3d& world_from_velodyne, const PlyMetadata& metadata);
  void Finish();

 private:
  void Open(std::ofstream* stream, const std::filesystem::path& path);
  void Line(std::ofstream* stream, const std::string& text, const std::filesystem::path& path);

  std::filesystem::path drive_dir_;
  std::ofstream image_times_, oxts_times_, velo_times_, velo_start_, velo_end_;
};

// "2026_03_14" for a time on 2026-03-14 (UTC).
std::string KittiDate(TimestampNs t);

}  // namespace edgecarve::sim
