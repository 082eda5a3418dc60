// Critical artifacts: pieces of the mesh floating in space that a sensor
// saw through. The paper counted them by hand; here a mesh sample is in
// observed free space when, for some used frame, it lies closer to the
// sensor than what the sensor measured in that direction by more than a
// margin: the Velodyne's returns (a spherical range image of each scan),
// or, with an exact surface, that surface rendered into each camera.
// Triangles whose samples are mostly in free space are grouped through
// shared edges; each group of at least min_area_m2 is one artifact, "on the
// camera path" when it comes within path_radius_m of the camera centres'
// polyline (it would block the view ahead).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/mesh/triangle_mesh.h"
#include "drivers/replay/kitti_raw.h"
#include "tools/eval/ground_truth.h"
#include "tools/eval/sampling.h"

namespace edgecarve::eval {

struct ArtifactOptions {
  double free_space_margin_m = 1.0;  // a sample must be this much short of the measurement, m
  double free_space_margin_relative = 0.05;  // plus this fraction of the measured range
  double min_area_m2 = 0.5;                  // smallest group counted as an artifact, m^2
  double path_radius_m = 2.0;                // "on the camera path" distance, m
  double azimuth_bin_deg = 0.25;             // Velodyne range image bins, degrees
  double elevation_bin_deg = 0.5;
  int num_threads = 2;

  std::string Check() const;
};

struct ArtifactReport {
  std::size_t free_space_samples = 0;  // mesh samples in observed free space
  double free_space_area_m2 = 0.0;     // their share of the mesh area
  std::size_t artifacts = 0;
  std::size_t artifacts_on_path = 0;
  std::vector<double> artifact_areas_m2;  // largest first
};

// What a sensor says about each sample.
inline constexpr std::uint8_t kNoEvidence = 0;  // not measured (occluded, out of the scan)
inline constexpr std::uint8_t kFreeSpace = 1;   // seen through: in observed free space
inline constexpr std::uint8_t kObserved = 2;    // measured there, within the margin

// Per sample, kFreeSpace, kObserved or kNoEvidence. CountArtifacts counts
// kFreeSpace only.
// A scan speaks only for samples inside its own frame's camera image
// within max_range_m, the region its ground truth points come from.
std::vector<std::uint8_t> FreeSpaceFromVelodyne(const KittiRawDrive& drive,
                                                const std::vector<CameraView>& views,
                                                const std::vector<Eigen::Vector3d>& samples,
                                                double max_range_m, const ArtifactOptions& options);
std::vector<std::uint8_t> FreeSpaceFromSurface(const TriangleMesh& surface,
                                               const PinholeIntrinsics& intrinsics,
                                               const std::vector<CameraView>& views,
                                               const std::vector<Eigen::Vector3d>& samples,
                                               double max_range_m, const ArtifactOptions& options);

ArtifactReport CountArtifacts(const TriangleMesh& mesh, const SurfaceSamples& samples,
                              const std::vector<std::uint8_t>& free_space,
                              const std::vector<CameraView>& views, const ArtifactOptions& options);

}  // namespace edgecarve::eval
