// Free-space figures of edgecarve-eval: how much of the mesh lies where the
// sensors saw empty space. gt -> mesh cannot see such surface (a ground-truth
// point behind a false wall is still close to the real surface in the mesh);
// these tests can.
//
//  - Laser rays: every Velodyne return of a used frame that projects inside
//    camera 0's image, in front of it and within max_range_m of its centre,
//    is a ray from the laser centre to the return, empty up to the return.
//    The first intersection of the ray with the mesh (exact predicates,
//    CGAL AABB tree) classifies it: blocked (first hit more than tau before
//    the return), agree (within tau of it), beyond (later, or no hit).
//  - Camera rays: the same from camera 0's centre toward each of those
//    returns: a false surface that hides the true one from the camera.
//  - Exact surface (generated drives): rays from camera 0 to the depth of
//    the exact surface rendered into that camera, on a pixel grid.
//  - Driven corridor: the vehicle body box (camera-0 frame) swept along the
//    trajectory must be empty; the mesh area inside the union of the boxes
//    and the triangles touching it.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/common/camera.h"
#include "core/common/image.h"
#include "core/common/pose.h"
#include "core/mesh/triangle_mesh.h"
#include "drivers/replay/kitti_raw.h"
#include "tools/eval/ground_truth.h"

namespace edgecarve::eval {

// Axis-aligned box in the camera-0 frame (x right, y down, z forward), metres.
struct BodyBox {
  double x_min = -0.9;
  double x_max = 0.9;
  double y_min = 0.0;   // camera height
  double y_max = 1.40;  // 0.25 m above the road for a camera 1.65 m above it
  double z_min = -3.0;  // behind camera 0
  double z_max = 1.0;   // ahead of it

  // The default KITTI body for a camera `camera_height_m` above the road:
  // 1.8 m wide, from 0.25 m above the road up to the camera, 3 m behind to
  // 1 m ahead of the camera.
  static BodyBox ForCameraHeight(double camera_height_m);
  bool Contains(const Eigen::Vector3d& point_in_camera) const;
  std::array<double, 6> AsArray() const { return {x_min, x_max, y_min, y_max, z_min, z_max}; }
  std::string Check() const;
};

struct FreeSpaceOptions {
  double tau_m = 0.5;         // agree band around the return, metres
  double max_range_m = 30.0;  // returns within this distance of camera 0's centre, metres
  // Depth bands of the reports, metres; the last band also takes the
  // returns beyond its upper edge (a laser range may exceed max_range_m by
  // the camera-laser offset).
  std::vector<double> band_edges_m = {0.0, 10.0, 20.0, 30.0};
  std::size_t ray_stride = 1;    // every k-th return of each scan (1 = every return)
  std::size_t worst_frames = 5;  // frames listed as worst (highest blocked share)
  int gt_pixel_step = 4;         // exact-surface rays on every k-th pixel in u and v
  // Default camera height above the road when the data give none (KITTI's
  // rig and edgecarve-sim's default), metres.
  double default_camera_height_m = 1.65;
  int num_threads = 2;

  std::string Check() const;
};

enum class RayClass : std::uint8_t { kBlocked = 0, kAgree = 1, kBeyond = 2 };
const char* RayClassName(RayClass c);

// blocked: first_hit_m < return_m - tau; agree: |first_hit_m - return_m| <=
// tau; beyond: later or no hit (nullopt).
RayClass ClassifyRay(std::optional<double> first_hit_m, double return_m, double tau_m);

struct RayHit {
  double distance_m = 0.0;     // from the ray's origin
  std::uint32_t triangle = 0;  // index into the mesh
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
};

// First intersection of rays with a mesh through a CGAL AABB tree of its
// triangles (exact predicates, double constructions). Degenerate triangles
// (collinear corners, zero area) are left out. Queries are read-only and may
// run from many threads at once. Throws std::invalid_argument for a
// triangle with an out-of-range index.
class MeshRayCaster {
 public:
  explicit MeshRayCaster(const TriangleMesh& mesh);
  ~MeshRayCaster();
  MeshRayCaster(const MeshRayCaster&) = delete;
  MeshRayCaster& operator=(const MeshRayCaster&) = delete;

  // First point of the mesh on the ray from `origin` through `through`
  // (a ray lying in a triangle's plane hits at its nearest point), nullopt
  // when none or origin == through.
  std::optional<RayHit> FirstHit(const Eigen::Vector3d& origin,
                                 const Eigen::Vector3d& through) const;
  bool empty() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct ClassCounts {
  std::size_t blocked = 0;
  std::size_t agree = 0;
  std::size_t beyond = 0;

  void Add(RayClass c);
  std::size_t rays() const { return blocked + agree + beyond; }
  // Shares of all rays (0 when there is none).
  double BlockedShare() const;
  double AgreeShare() const;
  double BeyondShare() const;
};

struct FrameCounts {
  std::size_t frame = 0;  // frame index in the drive
  ClassCounts counts;
};

struct RayTestReport {
  ClassCounts overall;
  std::vector<double> band_edges_m;  // bands[i] is [edges[i], edges[i+1])
  std::vector<ClassCounts> bands;    // by range from the ray's origin
  // The same edges over the return's depth along camera 0's optical axis
  // (z in the camera frame), the other common reading of "depth".
  std::vector<ClassCounts> depth_bands;
  std::vector<FrameCounts> per_frame;  // every used frame, in order
  // Indices into per_frame of the frames with the highest blocked share
  // (frames without rays left out; ties by frame order).
  std::vector<std::size_t> worst;
};

// One scan in the world frame: the laser centre and its returns.
struct LaserScan {
  Eigen::Vector3d centre_in_world = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> points_in_world;
};

// A ray of the laser and camera tests, for the pictures.
struct LaserRay {
  std::uint32_t view = 0;  // index into the views
  float u = 0.0F;          // pixel of the return in camera 0 of that frame
  float v = 0.0F;
  RayClass laser = RayClass::kBeyond;
  RayClass camera = RayClass::kBeyond;
  Eigen::Vector3f laser_hit = Eigen::Vector3f::Zero();  // first hit of a blocked laser ray
  float laser_short_m = 0.0F;  // how far before the return that hit is, metres
};

struct LaserRayTests {
  RayTestReport laser;   // bands by range from the laser centre
  RayTestReport camera;  // bands by range from camera 0's centre
  std::vector<LaserRay> rays;
};

// The laser and camera tests; scan(i) gives the scan of views[i] (it may
// throw InputError, which passes through).
LaserRayTests LaserFreeSpace(const std::vector<CameraView>& views,
                             const PinholeIntrinsics& intrinsics,
                             const std::function<LaserScan(std::size_t)>& scan,
                             const MeshRayCaster& mesh, const FreeSpaceOptions& options);
// The scan of a drive's frame as the Velodyne ground truth takes it: every
// return moved by the Velodyne pose at the scan time, which is also the
// laser centre.
LaserScan DriveLaserScan(const KittiRawDrive& drive, std::size_t frame);

// Blocked laser rays split by where their first hit lies. A hit within
// `distance_m` of the ground truth (the returns of every used frame, or the
// exact surface) is surface where a surface is, crossed early by a ray that
// grazes it: mostly road and walls seen at a low angle, whose mesh lies a
// few centimetres off (at 20 m, 5 cm of height puts the hit 0.6 m early). A
// hit farther away is matter where no sensor saw any: a false wall.
struct OffSurfaceReport {
  double distance_m = 0.0;
  std::size_t rays = 0;         // all laser rays of the test
  std::size_t blocked = 0;      // of which blocked
  std::size_t off_surface = 0;  // of which blocked with the hit off the surface
  std::size_t worst_frame = 0;  // frame with the highest off-surface share of its rays
  double worst_share = 0.0;
  double Share() const;  // off_surface / rays (0 without rays)
  double ShareOfBlocked() const;
};

// `distance_to_truth(p)` is the distance from p to the ground truth, metres.
OffSurfaceReport BlockedOffSurface(
    const LaserRayTests& tests, const std::vector<CameraView>& views,
    const std::function<double(const Eigen::Vector3d&)>& distance_to_truth, double distance_m,
    int num_threads);

// Rays from camera 0 to the exact surface: the surface rendered into each
// view, on a grid of every options.gt_pixel_step-th pixel, within
// max_range_m of the camera centre. Bands by range from the camera centre.
RayTestReport SurfaceFreeSpace(const TriangleMesh& surface, const PinholeIntrinsics& intrinsics,
                               const std::vector<CameraView>& views, const MeshRayCaster& mesh,
                               const FreeSpaceOptions& options);

struct CorridorReport {
  std::size_t first_frame = 0;  // the sweep's frames, [first, last) of the drive
  std::size_t last_frame = 0;
  BodyBox box;
  double area_m2 = 0.0;       // mesh area inside the union of the boxes
  std::size_t triangles = 0;  // triangles touching some box (closed boxes)
};

// The mesh inside the union of `box` placed at each camera pose (one per
// frame of the sweep), by exact clipping: each triangle touching boxes
// k_0 < k_1 < ... is clipped to box k_i minus boxes k_0 .. k_{i-1} (convex
// pieces, planes in double precision), so overlapping boxes never count an
// area twice. "Touching" is an exact triangle-box test (CGAL) in the box's
// frame, closed boxes.
CorridorReport DrivenCorridor(const TriangleMesh& mesh,
                              const std::vector<Rigid3d>& world_from_cameras, const BodyBox& box);

// Height of camera 0 above the road from the laser returns on the road just
// ahead (camera frame |x| < 1 m, 4 m < z < 8 m, more than 0.8 m below the
// camera): per scan the median depth below the camera, then the median over
// scans; nullopt when no scan has such returns.
std::optional<double> EstimateCameraHeight(const std::vector<CameraView>& views,
                                           const std::function<LaserScan(std::size_t)>& scan);

// Everything the program reports.
struct FreeSpaceReport {
  double tau_m = 0.0;
  std::size_t ray_stride = 1;
  int gt_pixel_step = 0;
  std::optional<RayTestReport> laser;                 // none without Velodyne scans
  std::optional<RayTestReport> camera;                // none without Velodyne scans
  std::optional<OffSurfaceReport> laser_off_surface;  // none without Velodyne scans
  std::optional<CorridorReport> corridor;
  std::string camera_height_source;  // "velodyne", "default" or "body_box" (given)
  double camera_height_m = 0.0;
  std::optional<RayTestReport> gt_surface;  // with --gt-mesh
  std::vector<std::string> pictures;        // files written
  double seconds = 0.0;                     // wall time of the free-space tests
};

// Pictures. The camera image (grey; black when `image` is null) with the
// returns of view `view` drawn at their pixels, coloured by the laser ray's
// class: blocked red, agree green, beyond blue. Throws InputError when the
// PNG cannot be written.
void WriteFreeSpaceView(const LaserRayTests& tests, std::size_t view,
                        const PinholeIntrinsics& intrinsics, const GrayImage* image,
                        const std::filesystem::path& png_path);
// Top-down (x east right, y north up) map: the mesh within reach of the
// cameras in grey, the camera path in white, and the first hit points of
// the blocked laser rays coloured by how far before their return they are
// (turbo colour map, 0 to 10 m), with a colour bar. Throws InputError when
// the PNG cannot be written.
void WriteBlockedTopDown(const TriangleMesh& mesh, const LaserRayTests& tests,
                         const std::vector<CameraView>& views, double max_range_m,
                         double metres_per_pixel, const std::filesystem::path& png_path);

}  // namespace edgecarve::eval
