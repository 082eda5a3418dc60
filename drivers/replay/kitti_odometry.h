// Reader of a KITTI odometry sequence.
//
// Layout: <root>/sequences/NN/{image_0/NNNNNN.png, times.txt, calib.txt} and
// the ground-truth poses in <root>/poses/NN.txt (or <sequence>/poses.txt).
// World frame: the poses file's frame, i.e. camera 0 of the first frame
// (x right, y down, z forward); there is no geodetic origin. Each pose line
// is the 3x4 world_from_camera of rectified camera 0; intrinsics from P0.
// times.txt holds seconds from the sequence start, converted to int64 ns.
#pragma once

#include <filesystem>
#include <vector>

#include "core/common/camera.h"
#include "core/common/image.h"
#include "core/common/pose.h"

namespace edgecarve {

class KittiOdometrySequence {
 public:
  // Throws InputError (file:line) for a bad calib, times or poses file, or
  // when the counts of images, times and poses disagree.
  static KittiOdometrySequence Open(const std::filesystem::path& sequence_dir);

  std::size_t NumFrames() const { return times_.size(); }
  TimestampNs FrameTime(std::size_t i) const { return times_[i]; }
  const Rigid3d& WorldFromCamera(std::size_t i) const { return world_from_camera_[i]; }
  const PinholeIntrinsics& Intrinsics() const { return intrinsics_; }
  std::filesystem::path ImagePath(std::size_t i) const;
  GrayImage LoadImage(std::size_t i) const;  // throws InputError

 private:
  std::filesystem::path sequence_dir_;
  PinholeIntrinsics intrinsics_;
  std::vector<TimestampNs> times_;
  std::vector<Rigid3d> world_from_camera_;
};

// Decodes an 8-bit grey image file, checking its size; throws InputError.
GrayImage LoadGrayImage(const std::filesystem::path& path, int expected_width, int expected_height);

}  // namespace edgecarve
