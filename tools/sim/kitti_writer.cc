#include "tools/sim/kitti_writer.h"

#include <opencv2/imgcodecs.hpp>

#include <cerrno>
#include <cstdio>

#include "core/common/error.h"
#include "tools/sim/trajectory.h"

namespace edgecarve::sim {
namespace fs = std::filesystem;
namespace {

// Field list of the OXTS records, one "name: description" line each, in
// the order of the 30 numbers (our own wording of the format).
constexpr const char* kDataFormat =
    "lat: WGS84 latitude of the IMU, degrees\n"
    "lon: WGS84 longitude of the IMU, degrees\n"
    "alt: ellipsoidal height of the IMU, metres\n"
    "roll: rotation about the forward axis, rad (left side up is positive)\n"
    "pitch: rotation about the left axis, rad (front down is positive)\n"
    "yaw: heading, rad (0 = east, counter-clockwise positive, in -pi..pi)\n"
    "vn: northward velocity, m/s\n"
    "ve: eastward velocity, m/s\n"
    "vf: forward velocity in the level frame, m/s\n"
    "vl: leftward velocity in the level frame, m/s\n"
    "vu: upward velocity, m/s\n"
    "ax: specific force along the body x (forward) axis, m/s^2\n"
    "ay: specific force along the body y (left) axis, m/s^2\n"
    "az: specific force along the body z (up) axis, m/s^2\n"
    "af: specific force forward in the level frame, m/s^2\n"
    "al: specific force leftward in the level frame, m/s^2\n"
    "au: specific force upward in the level frame, m/s^2\n"
    "wx: angular rate about the body x axis, rad/s\n"
    "wy: angular rate about the body y axis, rad/s\n"
    "wz: angular rate about the body z axis, rad/s\n"
    "wf: angular rate about the level forward axis, rad/s\n"
    "wl: angular rate about the level left axis, rad/s\n"
    "wu: angular rate about the up axis, rad/s\n"
    "pos_accuracy: horizontal position accuracy, m\n"
    "vel_accuracy: horizontal velocity accuracy, m/s\n"
    "navstat: navigation status code\n"
    "numsats: satellites tracked\n"
    "posmode: position mode code of the GNSS receiver\n"
    "velmode: velocity mode code of the GNSS receiver\n"
    "orimode: orientation mode code of the GNSS receiver\n";

std::string Indexed(int index, const char* extension) {
  char name[32];
  std::snprintf(name, sizeof(name), "%010d%s", index, extension);
  return name;
}

void MakeDirs(const fs::path& dir) {
  std::error_code error;
  fs::create_directories(dir, error);
  if (error || !fs::is_directory(dir)) {
    throw InputError(dir.string(), "cannot create directory: " + error.message());
  }
}

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.flush();
  if (!out) throw InputError(path.string(), "cannot write: " + ErrnoText(errno));
}

}  // namespace

std::string KittiDate(TimestampNs t) {
  std::string date = FormatCalendarTimestamp(t).substr(0, 10);
  for (char& c : date) {
    if (c == '-') c = '_';
  }
  return date;
}

KittiWriter::KittiWriter(const fs::path& root, TimestampNs start_time, int drive_number,
                         const Rig& rig, bool images, bool lidar) {
  const std::string date = KittiDate(start_time);
  char drive[64];
  std::snprintf(drive, sizeof(drive), "%s_drive_%04d_sync", date.c_str(), drive_number);
  const fs::path date_dir = root / date;
  drive_dir_ = date_dir / drive;
  MakeDirs(drive_dir_ / "oxts" / "data");
  WriteText(date_dir / "calib_cam_to_cam.txt", CalibCamToCamText(rig));
  WriteText(date_dir / "calib_imu_to_velo.txt", CalibImuToVeloText(rig));
  WriteText(date_dir / "calib_velo_to_cam.txt", CalibVeloToCamText(rig));
  WriteText(drive_dir_ / "oxts" / "dataformat.txt", kDataFormat);
  Open(&oxts_times_, drive_dir_ / "oxts" / "timestamps.txt");
  if (images) {
    MakeDirs(drive_dir_ / "image_00" / "data");
    Open(&image_times_, drive_dir_ / "image_00" / "timestamps.txt");
  }
  if (lidar) {
    const fs::path velo = drive_dir_ / "velodyne_points";
    MakeDirs(velo / "data");
    Open(&velo_times_, velo / "timestamps.txt");
    Open(&velo_start_, velo / "timestamps_start.txt");
    Open(&velo_end_, velo / "timestamps_end.txt");
  }
}

void KittiWriter::Open(std::ofstream* stream, const fs::path& path) {
  stream->open(path, std::ios::binary | std::ios::trunc);
  if (!*stream) throw InputError(path.string(), "cannot create: " + ErrnoText(errno));
}

void KittiWriter::Line(std::ofstream* stream, const std::string& text, const fs::path& path) {
  *stream << text << '\n';
  if (!*stream) throw InputError(path.string(), "write failed");
}

void KittiWriter::WriteImage(int index, TimestampNs t, const GrayImage& image,
                             int png_compression) {
  const fs::path path = drive_dir_ / "image_00" / "data" / Indexed(index, ".png");
  const cv::Mat mat(image.height, image.width, CV_8UC1, const_cast<std::uint8_t*>(image.data()));
  bool ok = false;
  try {
    ok = cv::imwrite(path.string(), mat, {cv::IMWRITE_PNG_COMPRESSION, png_compression});
  } catch (const cv::Exception& e) {
    throw InputError(path.string(), std::string("PNG write failed: ") + e.what());
  }
  if (!ok) throw InputError(path.string(), "PNG write failed");
  Line(&image_times_, FormatCalendarTimestamp(t), drive_dir_ / "image_00" / "timestamps.txt");
}

void KittiWriter::WriteOxts(int index, TimestampNs t, const OxtsRecord& record) {
  WriteText(drive_dir_ / "oxts" / "data" / Indexed(index, ".txt"), FormatOxts(record) + "\n");
  Line(&oxts_times_, FormatCalendarTimestamp(t), drive_dir_ / "oxts" / "timestamps.txt");
}

void KittiWriter::WriteVelodyne(int index, TimestampNs t, const std::vector<LidarPoint>& points) {
  const fs::path dir = drive_dir_ / "velodyne_points";
  const fs::path path = dir / "data" / Indexed(index, ".bin");
  std::vector<float> data;
  data.reserve(points.size() * 4);
  for (const LidarPoint& p : points) {
    data.push_back(p.point_in_velodyne.x());
    data.push_back(p.point_in_velodyne.y());
    data.push_back(p.point_in_velodyne.z());
    data.push_back(p.reflectance);
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data.data()),
            static_cast<std::streamsize>(data.size() * sizeof(float)));
  out.flush();
  if (!out) throw InputError(path.string(), "cannot write: " + ErrnoText(errno));
  const std::string stamp = FormatCalendarTimestamp(t);
  Line(&velo_times_, stamp, dir / "timestamps.txt");
  Line(&velo_start_, stamp, dir / "timestamps_start.txt");
  Line(&velo_end_, stamp, dir / "timestamps_end.txt");
}

void KittiWriter::WriteVelodyneWorldPly(int index, const std::vector<LidarPoint>& points,
                                        const Rigid3d& world_from_velodyne,
                                        const PlyMetadata& metadata) {
  const fs::path dir = drive_dir_ / "velodyne_points" / "world_ply";
  if (index == 0 || !fs::is_directory(dir)) MakeDirs(dir);
  PlyPointCloud cloud;
  std::vector<float> reflectance;
  cloud.points.reserve(points.size());
  reflectance.reserve(points.size());
  for (const LidarPoint& p : points) {
    cloud.points.push_back(world_from_velodyne * p.point_in_velodyne.cast<double>());
    reflectance.push_back(p.reflectance);
  }
  cloud.scalars.emplace_back("reflectance", std::move(reflectance));
  const fs::path path = dir / Indexed(index, ".ply");
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw InputError(path.string(), "cannot create: " + ErrnoText(errno));
  WritePlyPointCloud(cloud, metadata, out);
}

void KittiWriter::Finish() {
  for (std::ofstream* stream :
       {&image_times_, &oxts_times_, &velo_times_, &velo_start_, &velo_end_}) {
    if (!stream->is_open()) continue;
    stream->flush();
    if (!*stream) throw InputError(drive_dir_.string(), "timestamp write failed");
    stream->close();
  }
}

}  // namespace edgecarve::sim
