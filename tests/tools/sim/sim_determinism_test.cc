// Same seed and options give byte-identical drives; another seed does not.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <map>
#include <sstream>

#include "tests/common/test_support.h"
#include "tools/sim/simulator.h"

namespace edgecarve::sim {
namespace {

std::map<std::string, std::string> ReadTree(const std::filesystem::path& root) {
  std::map<std::string, std::string> files;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(root)) {
    if (!entry.is_regular_file()) continue;
    std::ifstream in(entry.path(), std::ios::binary);
    files[std::filesystem::relative(entry.path(), root).string()] =
        std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  return files;
}

SimOptions EverythingOn() {
  SimOptions options;
  options.frames = 5;
  options.seed = 42;
  options.path = PathShape::kSBends;
  options.moving_car = true;
  options.traffic = true;
  options.motion_blur_samples = 2;
  options.sensor_noise_dn = 2.0;
  options.pose_jitter_m = 0.05;
  options.pose_jitter_rad = 0.001;
  options.pose_drift_m_per_100m = 0.5;
  options.lidar_azimuth_steps = 200;
  return options;
}

TEST(SimDeterminism, SameSeedSameBytes) {
  testing::TempDir a, b, c;
  WriteDrive(EverythingOn(), a.path());
  WriteDrive(EverythingOn(), b.path());
  SimOptions other = EverythingOn();
  other.seed = 43;
  WriteDrive(other, c.path());
  const auto first = ReadTree(a.path()), second = ReadTree(b.path()), third = ReadTree(c.path());
  EXPECT_GE(first.size(), 5u * 3u + 9u);
  ASSERT_EQ(first.size(), second.size());
  for (const auto& [name, bytes] : first) {
    ASSERT_TRUE(second.count(name)) << name;
    EXPECT_TRUE(bytes == second.at(name)) << name << " differs between identical runs";
  }
  const std::string image = "2026_03_14/2026_03_14_drive_0001_sync/image_00/data/0000000002.png";
  ASSERT_TRUE(third.count(image));
  EXPECT_NE(first.at(image), third.at(image));
}

TEST(SimDeterminism, PoseNoiseLeavesTheFirstRecordExact) {
  testing::TempDir noisy_dir, clean_dir;
  SimOptions clean = EverythingOn();
  clean.pose_jitter_m = clean.pose_jitter_rad = clean.pose_drift_m_per_100m = 0.0;
  WriteDrive(EverythingOn(), noisy_dir.path());
  WriteDrive(clean, clean_dir.path());
  const auto noisy = ReadTree(noisy_dir.path()), exact = ReadTree(clean_dir.path());
  const std::string oxts = "2026_03_14/2026_03_14_drive_0001_sync/oxts/data/";
  // Pose fields (lat lon alt roll pitch yaw) of record 0 are exact; the
  // accuracy field reports the configured noise.
  auto pose_fields = [](const std::string& line) {
    std::istringstream in(line);
    std::string out, token;
    for (int i = 0; i < 6 && in >> token; ++i) out += token + " ";
    return out;
  };
  EXPECT_EQ(pose_fields(noisy.at(oxts + "0000000000.txt")),
            pose_fields(exact.at(oxts + "0000000000.txt")));
  EXPECT_NE(noisy.at(oxts + "0000000003.txt"), exact.at(oxts + "0000000003.txt"));
  // Images stay exact under pose noise.
  const std::string png = "2026_03_14/2026_03_14_drive_0001_sync/image_00/data/0000000003.png";
  EXPECT_EQ(noisy.at(png), exact.at(png));
}

TEST(SimDeterminism, StreetDoesNotDependOnTheLidarOptionsOrDriveLength) {
  SimOptions with_lidar;
  with_lidar.frames = 50;
  SimOptions without = with_lidar;
  without.lidar = false;
  without.frames = 5;
  SimOptions long_range = with_lidar;
  long_range.lidar_max_range_m = 250.0;
  Simulator a(with_lidar), b(without), c(long_range);
  for (Simulator* sim : {&a, &b, &c}) sim->PrepareFrame(4);
  const GrayImage image = a.RenderImage();
  EXPECT_EQ(image.pixels, b.RenderImage().pixels);
  EXPECT_EQ(image.pixels, c.RenderImage().pixels);
}

}  // namespace
}  // namespace edgecarve::sim
