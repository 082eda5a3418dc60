// Grey frames of a drive for the camera tests (V4L2 shim, Aravis fake):
//  1. a drive generated on the spot by edgecarve-sim when it is built,
//  2. else $EDGECARVE_CAMERA_TEST_DRIVE or the KITTI sample (centre crop),
//  3. else synthetic patterns.
#pragma once

#include <opencv2/imgcodecs.hpp>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "tests/common/test_support.h"

namespace edgecarve::testing {

inline std::optional<std::filesystem::path> GenerateSimDrive(const std::filesystem::path& dir,
                                                             int width, int height, int frames) {
  const auto sim = BuiltProgram("edgecarve-sim");
  if (!std::filesystem::exists(sim)) return std::nullopt;
  const auto out = dir / "sim";
  const std::string cmd = sim.string() + " --out " + out.string() + " --frames " +
                          std::to_string(frames) + " --width " + std::to_string(width) +
                          " --height " + std::to_string(height) + " --fx " +
                          std::to_string(width * 0.8) + " --fy " + std::to_string(width * 0.8) +
                          " --cx " + std::to_string(width / 2.0) + " --cy " +
                          std::to_string(height / 2.0) + " --no-lidar --no-gt-mesh";
  std::string log;
  if (RunCommand(cmd, &log) != 0) return std::nullopt;
  for (const auto& date : std::filesystem::directory_iterator(out)) {
    if (!date.is_directory()) continue;
    for (const auto& d : std::filesystem::directory_iterator(date.path())) {
      if (d.is_directory() && std::filesystem::exists(d.path() / "image_00/data")) return d.path();
    }
  }
  return std::nullopt;
}

inline std::vector<std::vector<std::uint8_t>> DriveFrames(const std::filesystem::path& dir,
                                                          int width, int height, int count,
                                                          std::string* source) {
  std::optional<std::filesystem::path> drive = GenerateSimDrive(dir, width, height, count);
  *source = drive ? "edgecarve-sim" : "";
  if (!drive) {
    drive = KittiSampleDrive();
    if (const char* d = std::getenv("EDGECARVE_CAMERA_TEST_DRIVE"))
      drive = std::filesystem::path(d);
    if (drive) *source = drive->string();
  }
  std::vector<std::vector<std::uint8_t>> frames;
  for (int i = 0; i < count; ++i) {
    std::vector<std::uint8_t> px(static_cast<std::size_t>(width) * height);
    bool loaded = false;
    if (drive) {
      char name[32];
      std::snprintf(name, sizeof name, "%010d.png", i);
      const cv::Mat img =
          cv::imread((*drive / "image_00/data" / name).string(), cv::IMREAD_GRAYSCALE);
      if (img.cols >= width && img.rows >= height) {
        const int x0 = (img.cols - width) / 2, y0 = (img.rows - height) / 2;
        for (int y = 0; y < height; ++y) std::copy_n(img.ptr(y0 + y) + x0, width, &px[y * width]);
        loaded = true;
      }
    }
    if (!loaded) {
      *source = "synthetic";
      for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x)
          px[y * width + x] = static_cast<std::uint8_t>(x * (i + 2) + y);
    }
    frames.push_back(std::move(px));
  }
  return frames;
}

}  // namespace edgecarve::testing
