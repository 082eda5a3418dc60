// edgecarve-sim: writes a synthetic urban drive in the KITTI raw layout.
// Exit codes: 0 success, 1 runtime failure (I/O), 2 bad command line.
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/common/error.h"
#include "core/common/time.h"
#include "tools/sim/simulator.h"

namespace {

using edgecarve::sim::SimOptions;

constexpr const char* kUsage = R"(Usage: edgecarve-sim --out DIR [options]

Writes a synthetic urban drive with exact ground truth in the KITTI raw layout:
DIR/<date>/calib_*.txt and DIR/<date>/<date>_drive_NNNN_sync/{image_00,oxts,
velodyne_points,gt_mesh.ply}. Same seed and options give byte-identical files.

Drive:
  --frames N             frames (images, OXTS records, scans) [100]
  --fps HZ               frame rate [10]
  --speed MPS            vehicle speed, m/s [10]
  --seed N               scene and noise seed [1]
  --path SHAPE           straight | curves | sbends | turns (90-degree junction turns) [curves]
  --heading DEG          initial heading, 0 = east, counter-clockwise [15]
  --turn-radius M        radius of junction turns [20]
  --origin LAT,LON,ALT   geodetic origin of the road under the start [48.137154,11.576124,519]
  --start-time TIME      first timestamp, "YYYY-MM-DD hh:mm:ss[.frac]" UTC [2026-03-14 10:00:00]
  --drive N              drive number NNNN in the folder name [1]
Camera:
  --width PX --height PX --fx PX --fy PX --cx PX --cy PX   rectified intrinsics [KITTI-like 1242x375]
  --camera-height M      optical centre above the road [1.65]
  --supersampling N      samples per pixel along each axis, 1..4 [2]
  --noise DN             read noise sigma in grey levels, 0 = off [1]
  --exposure-variation X relative amplitude of slow gain changes [0.15]
  --motion-blur N        sub-frames averaged over the exposure, 1 = off [1]
  --exposure-time S      exposure (motion blur span), s [0.008]
  --body-motion DEG      roll/pitch body oscillation amplitude [0.3]
Scene:
  --tile-length M        streaming tile length [50]
  --moving-car           add an oncoming car (dynamic, not in gt_mesh.ply)
  --traffic              add movers: the oncoming car, two cars ahead pulling away, a crossing
                         car, a pedestrian (dynamic, not in gt_mesh.ply; boxes in movers.txt)
Lidar:
  --no-lidar             no velodyne_points
  --lidar-azimuth-steps N  firings per revolution per beam [1000]
  --lidar-range M        maximum range [120]
  --lidar-world-ply      also write each scan in the world frame (velodyne_points/world_ply/*.ply)
Pose noise (OXTS files only; record 0 stays exact):
  --pose-jitter M        white position noise sigma [0]
  --pose-jitter-rad R    white yaw noise sigma [0]
  --pose-drift M         position drift per 100 m travelled [0]
Output:
  --no-images            no image_00
  --no-gt-mesh           no gt_mesh.ply
  --png-compression N    zlib level 0..9 [1]
  --quiet                no summary on stdout
  --help                 this text
)";

struct UsageError {
  std::string message;
};

double ParseDouble(std::string_view flag, const std::string& text) {
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size()) {
    throw UsageError{std::string(flag) + ": not a number: '" + text + "'"};
  }
  return value;
}

long long ParseInt(std::string_view flag, const std::string& text) {
  long long value = 0;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || result.ec != std::errc() || result.ptr != text.data() + text.size()) {
    throw UsageError{std::string(flag) + ": not an integer: '" + text + "'"};
  }
  return value;
}

int ParseIntRange(std::string_view flag, const std::string& text) {
  const long long value = ParseInt(flag, text);
  if (value < -1000000000LL || value > 1000000000LL) {
    throw UsageError{std::string(flag) + ": out of range: '" + text + "'"};
  }
  return static_cast<int>(value);
}

struct Command {
  SimOptions options;
  std::filesystem::path out;
  bool quiet = false;
  bool help = false;
};

Command Parse(int argc, char** argv) {
  Command command;
  SimOptions& o = command.options;
  std::vector<std::string> args(argv + 1, argv + argc);
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& flag = args[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) throw UsageError{flag + ": missing value"};
      return args[++i];
    };
    if (flag == "--help" || flag == "-h") {
      command.help = true;
    } else if (flag == "--out") {
      command.out = value();
    } else if (flag == "--frames") {
      o.frames = ParseIntRange(flag, value());
    } else if (flag == "--fps") {
      o.fps = ParseDouble(flag, value());
    } else if (flag == "--speed") {
      o.speed_mps = ParseDouble(flag, value());
    } else if (flag == "--seed") {
      const long long seed = ParseInt(flag, value());
      if (seed < 0) throw UsageError{"--seed: must be non-negative"};
      o.seed = static_cast<std::uint64_t>(seed);
    } else if (flag == "--path") {
      const std::string& name = value();
      const auto shape = edgecarve::sim::ParsePathShape(name);
      if (!shape)
        throw UsageError{"--path: unknown shape '" + name + "' (straight|curves|sbends|turns)"};
      o.path = *shape;
    } else if (flag == "--heading") {
      o.initial_heading_deg = ParseDouble(flag, value());
    } else if (flag == "--turn-radius") {
      o.turn_radius_m = ParseDouble(flag, value());
    } else if (flag == "--origin") {
      const std::string& text = value();
      const std::size_t a = text.find(','), b = text.find(',', a == std::string::npos ? a : a + 1);
      if (a == std::string::npos || b == std::string::npos) {
        throw UsageError{"--origin: expected LAT,LON,ALT, got '" + text + "'"};
      }
      o.origin_lat_deg = ParseDouble(flag, text.substr(0, a));
      o.origin_lon_deg = ParseDouble(flag, text.substr(a + 1, b - a - 1));
      o.origin_alt_m = ParseDouble(flag, text.substr(b + 1));
    } else if (flag == "--start-time") {
      const std::string& text = value();
      const auto t = edgecarve::ParseCalendarTimestamp(text);
      if (!t)
        throw UsageError{"--start-time: expected \"YYYY-MM-DD hh:mm:ss[.frac]\", got '" + text +
                         "'"};
      o.start_time_ns = *t;
    } else if (flag == "--drive") {
      o.drive_number = ParseIntRange(flag, value());
    } else if (flag == "--width") {
      o.intrinsics.width = ParseIntRange(flag, value());
    } else if (flag == "--height") {
      o.intrinsics.height = ParseIntRange(flag, value());
    } else if (flag == "--fx") {
      o.intrinsics.fx = ParseDouble(flag, value());
    } else if (flag == "--fy") {
      o.intrinsics.fy = ParseDouble(flag, value());
    } else if (flag == "--cx") {
      o.intrinsics.cx = ParseDouble(flag, value());
    } else if (flag == "--cy") {
      o.intrinsics.cy = ParseDouble(flag, value());
    } else if (flag == "--camera-height") {
      o.camera_height_m = ParseDouble(flag, value());
    } else if (flag == "--supersampling") {
      o.supersampling = ParseIntRange(flag, value());
    } else if (flag == "--noise") {
      o.sensor_noise_dn = ParseDouble(flag, value());
    } else if (flag == "--exposure-variation") {
      o.exposure_variation = ParseDouble(flag, value());
    } else if (flag == "--motion-blur") {
      o.motion_blur_samples = ParseIntRange(flag, value());
    } else if (flag == "--exposure-time") {
      o.exposure_time_s = ParseDouble(flag, value());
    } else if (flag == "--body-motion") {
      o.body_motion_deg = ParseDouble(flag, value());
    } else if (flag == "--tile-length") {
      o.tile_length_m = ParseDouble(flag, value());
    } else if (flag == "--moving-car") {
      o.moving_car = true;
    } else if (flag == "--traffic") {
      o.traffic = true;
    } else if (flag == "--no-lidar") {
      o.lidar = false;
    } else if (flag == "--lidar-azimuth-steps") {
      o.lidar_azimuth_steps = ParseIntRange(flag, value());
    } else if (flag == "--lidar-range") {
      o.lidar_max_range_m = ParseDouble(flag, value());
    } else if (flag == "--pose-jitter") {
      o.pose_jitter_m = ParseDouble(flag, value());
    } else if (flag == "--pose-jitter-rad") {
      o.pose_jitter_rad = ParseDouble(flag, value());
    } else if (flag == "--pose-drift") {
      o.pose_drift_m_per_100m = ParseDouble(flag, value());
    } else if (flag == "--lidar-world-ply") {
      o.lidar_world_ply = true;
    } else if (flag == "--no-images") {
      o.images = false;
    } else if (flag == "--no-gt-mesh") {
      o.gt_mesh = false;
    } else if (flag == "--png-compression") {
      o.png_compression = ParseIntRange(flag, value());
    } else if (flag == "--quiet") {
      command.quiet = true;
    } else {
      throw UsageError{"unknown option '" + flag + "'"};
    }
  }
  if (command.help) return command;
  if (command.out.empty()) throw UsageError{"--out DIR is required"};
  if (const std::string why = o.Check(); !why.empty()) throw UsageError{why};
  return command;
}

}  // namespace

int main(int argc, char** argv) {
  Command command;
  try {
    command = Parse(argc, argv);
  } catch (const UsageError& error) {
    std::cerr << "edgecarve-sim: " << error.message << "\nTry 'edgecarve-sim --help'.\n";
    return 2;
  }
  if (command.help) {
    std::cout << kUsage;
    return 0;
  }
  try {
    const edgecarve::sim::DriveSummary summary =
        edgecarve::sim::WriteDrive(command.options, command.out);
    if (!command.quiet) {
      std::printf("edgecarve-sim: wrote %d frames to %s in %.2f s\n", summary.frames,
                  summary.drive_dir.string().c_str(), summary.total_seconds);
      if (command.options.images && summary.render_seconds > 0) {
        std::printf("  images: %.1f frames/s rendered\n", summary.frames / summary.render_seconds);
      }
      if (command.options.lidar && summary.lidar_seconds > 0) {
        std::printf("  lidar: %.1f scans/s, %.0f points/scan\n",
                    summary.frames / summary.lidar_seconds,
                    static_cast<double>(summary.lidar_points) / summary.frames);
      }
      if (command.options.gt_mesh) {
        std::printf("  gt_mesh.ply: %llu vertices, %llu triangles\n",
                    static_cast<unsigned long long>(summary.gt_vertices),
                    static_cast<unsigned long long>(summary.gt_triangles));
      }
    }
  } catch (const edgecarve::InputError& error) {
    std::cerr << "edgecarve-sim: error: " << error.what() << "\n";
    return 1;
  } catch (const std::exception& error) {
    std::cerr << "edgecarve-sim: error: " << error.what() << "\n";
    return 1;
  }
  return 0;
}
