// Ground truth for edgecarve-eval: the surface a map of frames [first, last)
// of a drive should contain, as points in the drive's world frame.
//
// From the Velodyne: each scan of a used frame, moved to the world frame by
// the reader's pose chain at the scan time, kept where it projects inside
// that frame's camera image within max_range_m of the camera centre, then
// voxel-downsampled. From an exact surface (a generated drive's
// gt_mesh.ply): area-weighted samples of that mesh kept where some used
// camera sees them (inside the image, within range, not hidden by the mesh
// itself), then voxel-downsampled the same way.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/common/camera.h"
#include "core/common/geo.h"
#include "core/common/pose.h"
#include "core/mesh/triangle_mesh.h"
#include "drivers/replay/kitti_raw.h"

namespace edgecarve::eval {

// Half-open range of frame indices (0 .. NumFrames()) of the drive.
struct FrameRange {
  std::size_t first = 0;
  std::optional<std::size_t> last;  // exclusive; nullopt = to the end
};
// "A:B" (frames A..B-1), "A:" (A to the end), ":B", or "A" (one frame).
std::optional<FrameRange> ParseFrameRange(std::string_view text);

struct GroundTruthOptions {
  double max_range_m = 30.0;  // kept points lie within this distance of the camera centre, m
  double voxel_m = 0.1;       // voxel edge of the downsampling, m; 0 = keep every point
  double gt_mesh_samples_per_m2 = 400.0;         // density of exact-surface samples before voxels
  std::size_t max_gt_mesh_samples = 20'000'000;  // cap on exact-surface samples
  // A sample of the exact surface counts as seen when its depth exceeds the
  // rendered depth at its pixel by at most this fraction of the depth (or it
  // lies on the rendered triangle itself).
  double visibility_tolerance = 0.03;
  std::uint64_t seed = 1;  // sampling seed
  int num_threads = 2;

  std::string Check() const;
};

// One camera of the drive.
struct CameraView {
  std::size_t frame = 0;  // frame index in the drive
  Rigid3d world_from_camera = Rigid3d::Identity();
  Rigid3d camera_from_world = Rigid3d::Identity();
};

struct GroundTruth {
  std::vector<Eigen::Vector3d> points;  // point_in_world, downsampled
  std::size_t raw_points = 0;           // before downsampling
  std::vector<CameraView> views;        // the frames used, in order
  PinholeIntrinsics intrinsics;
  GeoOrigin origin;
  std::string frame = "enu";  // world frame convention, as in PLY metadata
  std::string source;         // "velodyne" or "gt_mesh"
  double max_range_m = 0.0;

  // True when p is inside the image of some view, in front of it and
  // within max_range_m of its centre.
  bool InAnyView(const Eigen::Vector3d& point_in_world) const;
};

// Resolves `range` against the drive; throws InputError when it is empty
// or beyond the drive's frames.
std::vector<CameraView> ViewsOf(const KittiRawDrive& drive, const FrameRange& range);

// Throws InputError for unreadable scans.
GroundTruth VelodyneGroundTruth(const KittiRawDrive& drive, const FrameRange& range,
                                const GroundTruthOptions& options);
GroundTruth MeshGroundTruth(const KittiRawDrive& drive, const TriangleMesh& gt_mesh,
                            const FrameRange& range, const GroundTruthOptions& options);
// The same for given cameras (ENU frame), without a drive.
GroundTruth MeshGroundTruth(const std::vector<CameraView>& views,
                            const PinholeIntrinsics& intrinsics, const GeoOrigin& origin,
                            const TriangleMesh& gt_mesh, const GroundTruthOptions& options);

// One point per occupied voxel: the input point nearest the voxel's
// centroid (a real measurement, not an average). Output order follows the
// voxels' first points, so it is deterministic.
std::vector<Eigen::Vector3d> VoxelDownsample(const std::vector<Eigen::Vector3d>& points,
                                             double voxel_m);

}  // namespace edgecarve::eval
