#include "tests/support/synthetic_scene.h"

#include <cmath>
#include <cstdint>

namespace edgecarve::testing {
namespace {

// Deterministic grey level of a texture cell.
double CellGrey(std::int64_t i, std::int64_t j, std::uint32_t salt) {
  std::uint64_t h = static_cast<std::uint64_t>(i) * 0x9E3779B97F4A7C15ULL ^
                    static_cast<std::uint64_t>(j) * 0xC2B2AE3D27D4EB4FULL ^ salt;
  h ^= h >> 29;
  h *= 0xBF58476D1CE4E5B9ULL;
  h ^= h >> 32;
  return 30.0 + static_cast<double>(h % 196);
}

}  // namespace

PinholeIntrinsics SyntheticScene::Intrinsics() const {
  PinholeIntrinsics k;
  k.fx = 500.0;
  k.fy = 500.0;
  k.cx = 319.5;
  k.cy = 239.5;
  k.width = 640;
  k.height = 480;
  return k;
}

Rigid3d SyntheticScene::WorldFromCamera(int frame) const {
  Rigid3d pose = Rigid3d::Identity();
  pose.translation() = Eigen::Vector3d(camera_step_m * frame, 0.0, 0.0);
  return pose;
}

Frame SyntheticScene::Render(int frame) const {
  const PinholeIntrinsics k = Intrinsics();
  const Eigen::Vector3d centre = WorldFromCamera(frame).translation();
  const double patch_y = -3.0 + patch_step_m * frame;
  const double patch_x = centre.x();  // stays in view
  Frame out;
  out.sequence = static_cast<std::uint64_t>(frame);
  out.time_ns = 100'000'000LL * frame;
  out.image = GrayImage(k.width, k.height);
  const int s = supersampling;
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      double sum = 0.0;
      for (int a = 0; a < s; ++a) {
        for (int b = 0; b < s; ++b) {
          const double x = (u - 0.5 + (b + 0.5) / s - k.cx) / k.fx;
          const double y = (v - 0.5 + (a + 0.5) / s - k.cy) / k.fy;
          const double pz = patch_z_m - centre.z();
          const double px = centre.x() + x * pz;
          const double py = centre.y() + y * pz;
          if (with_patch && std::abs(px - patch_x) < patch_half_size_m &&
              std::abs(py - patch_y) < patch_half_size_m) {
            sum += CellGrey(static_cast<std::int64_t>(std::floor((px - patch_x) / 0.25)),
                            static_cast<std::int64_t>(std::floor((py - patch_y) / 0.25)), 77U);
            continue;
          }
          const double wz = wall_z_m - centre.z();
          sum += CellGrey(
              static_cast<std::int64_t>(std::floor((centre.x() + x * wz) / texture_cell_m)),
              static_cast<std::int64_t>(std::floor((centre.y() + y * wz) / texture_cell_m)), 11U);
        }
      }
      out.image.pixels[static_cast<std::size_t>(v) * k.width + u] =
          static_cast<std::uint8_t>(std::lround(sum / (s * s)));
    }
  }
  return out;
}

double SyntheticScene::DistanceToWall(const Eigen::Vector3d& point_in_world) const {
  return std::abs(point_in_world.z() - wall_z_m);
}

}  // namespace edgecarve::testing
