#include "drivers/replay/kitti_odometry.h"

#include <opencv2/imgcodecs.hpp>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "core/common/error.h"
#include "core/common/options.h"
#include "drivers/replay/key_value_file.h"

namespace edgecarve {
namespace fs = std::filesystem;
namespace {

std::vector<std::string> ReadLines(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path.string(), "cannot open: " + ErrnoText(errno));
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  while (!lines.empty() && lines.back().find_first_not_of(" \t\r") == std::string::npos) {
    lines.pop_back();
  }
  return lines;
}

std::vector<double> ParseNumbers(const std::string& line, std::size_t count,
                                 const std::string& where) {
  std::vector<double> numbers;
  std::string token;
  if (!ParseNumberList(line, /*finite_only=*/true, &numbers, &token)) {
    throw InputError(where, "not a finite number: '" + token + "'");
  }
  if (numbers.size() != count) {
    throw InputError(where, "has " + std::to_string(numbers.size()) + " numbers, expected " +
                                std::to_string(count));
  }
  return numbers;
}

}  // namespace

GrayImage LoadGrayImage(const fs::path& path, int expected_width, int expected_height) {
  const cv::Mat decoded = cv::imread(path.string(), cv::IMREAD_GRAYSCALE);
  if (decoded.empty()) {
    throw InputError(path.string(), fs::exists(path) ? "cannot decode image (corrupt or not PNG)"
                                                     : "image file missing");
  }
  if (decoded.cols != expected_width || decoded.rows != expected_height) {
    throw InputError(path.string(), "image is " + std::to_string(decoded.cols) + "x" +
                                        std::to_string(decoded.rows) + ", calibration says " +
                                        std::to_string(expected_width) + "x" +
                                        std::to_string(expected_height));
  }
  GrayImage image(decoded.cols, decoded.rows);
  for (int y = 0; y < decoded.rows; ++y) {
    std::copy_n(decoded.ptr<std::uint8_t>(y), decoded.cols,
                image.data() + static_cast<std::size_t>(y) * decoded.cols);
  }
  return image;
}

KittiOdometrySequence KittiOdometrySequence::Open(const fs::path& sequence_dir) {
  KittiOdometrySequence sequence;
  sequence.sequence_dir_ = sequence_dir;
  const auto calib = KeyValueFile::Read(sequence_dir / "calib.txt");
  const auto p0 = calib.Matrix3x4("P0");
  const fs::path first_image = sequence_dir / "image_0" / "000000.png";
  const cv::Mat probe = cv::imread(first_image.string(), cv::IMREAD_GRAYSCALE);
  if (probe.empty()) throw InputError(first_image.string(), "missing or corrupt first image");
  sequence.intrinsics_ = {p0(0, 0), p0(1, 1), p0(0, 2), p0(1, 2), probe.cols, probe.rows};
  if (const std::string problem = CheckMessage(sequence.intrinsics_); !problem.empty()) {
    throw InputError((sequence_dir / "calib.txt").string(), "P0: " + problem);
  }

  const fs::path times_path = sequence_dir / "times.txt";
  const auto time_lines = ReadLines(times_path);
  for (std::size_t i = 0; i < time_lines.size(); ++i) {
    const std::string where = FileLine(times_path.string(), static_cast<int>(i + 1));
    const TimestampNs t = SecondsToNanos(ParseNumbers(time_lines[i], 1, where)[0]);
    if (!sequence.times_.empty() && t < sequence.times_.back()) {
      throw InputError(where, "timestamp goes backwards");
    }
    sequence.times_.push_back(t);
  }

  const std::string name = sequence_dir.filename().string();
  fs::path poses_path = sequence_dir.parent_path().parent_path() / "poses" / (name + ".txt");
  if (!fs::exists(poses_path)) poses_path = sequence_dir / "poses.txt";
  const auto pose_lines = ReadLines(poses_path);
  for (std::size_t i = 0; i < pose_lines.size(); ++i) {
    const auto n =
        ParseNumbers(pose_lines[i], 12, FileLine(poses_path.string(), static_cast<int>(i + 1)));
    Rigid3d pose = Rigid3d::Identity();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) pose.matrix()(r, c) = n[static_cast<std::size_t>(r * 4 + c)];
    }
    pose.linear() = Eigen::Quaterniond(pose.linear()).normalized().toRotationMatrix();
    sequence.world_from_camera_.push_back(pose);
  }
  if (sequence.world_from_camera_.size() != sequence.times_.size()) {
    throw InputError(poses_path.string(), "has " + std::to_string(pose_lines.size()) +
                                              " poses but times.txt has " +
                                              std::to_string(sequence.times_.size()) + " lines");
  }
  return sequence;
}

fs::path KittiOdometrySequence::ImagePath(std::size_t i) const {
  char name[32];
  std::snprintf(name, sizeof name, "%06zu.png", i);
  return sequence_dir_ / "image_0" / name;
}

GrayImage KittiOdometrySequence::LoadImage(std::size_t i) const {
  return LoadGrayImage(ImagePath(i), intrinsics_.width, intrinsics_.height);
}

}  // namespace edgecarve
