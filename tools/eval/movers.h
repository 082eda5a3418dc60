// Mover figures of a generated drive with traffic (edgecarve-sim --traffic,
// movers.txt; docs/EVALUATION.md, "Movers"): how much of the map lies on
// moving objects, and how much surface they left behind where they were.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/common/camera.h"
#include "core/common/image.h"
#include "core/common/map_input.h"
#include "core/common/pose.h"
#include "core/mesh/triangle_mesh.h"

namespace edgecarve::eval {

struct MoverBox {
  std::size_t frame = 0;
  TimestampNs time_ns = 0;
  int id = 0;
  std::string kind;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  // forward, left, up, m

  // Euclidean distance from p to the box (0 inside).
  double Distance(const Eigen::Vector3d& p) const;
  // Whether the ray origin + t dir, t > 0, meets the box grown by `margin`.
  bool RayHits(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double margin) const;
};

// Reads movers.txt (format in docs/SIM.md); throws InputError("file:line", ...).
std::vector<MoverBox> ReadMovers(const std::filesystem::path& path);

struct MoverOptions {
  double near_m = 0.5;              // surface "on a past position": within this of a box, m
  double static_clearance_m = 0.5;  // and farther than this from the static surface, m
  double ray_margin_m = 0.1;        // a point's first view ray meets a box grown by this, m
  double match_m = 0.002;           // mesh vertex = map point when this close, m
  double samples_per_m2 = 50.0;     // mesh samples for the area figure
  std::string Check() const;
};

struct MoversReport {
  std::string file;
  std::size_t movers = 0;                       // distinct movers in the used frames
  std::size_t boxes = 0;                        // (frame, mover) boxes in the used frames
  std::size_t first_frame = 0, last_frame = 0;  // used frames, last exclusive
  MoverOptions options;
  bool have_static = false;  // static-surface clearance applied (--gt-mesh)
  bool have_map = false;
  // Map points (--map): those whose first view ray meets a mover's box at
  // that view's frame and that lie off the static surface.
  std::size_t map_points = 0, map_points_on_movers = 0;
  // Of those, the ones that are vertices of the mesh (duplicated vertices
  // counted once), and all mesh vertices matched to a map point.
  std::size_t mesh_points = 0, mesh_points_on_movers = 0;
  std::vector<PointId> mesh_point_ids_on_movers;
  // The same mesh points by mover (id -> kind and count): the first box
  // their first view ray meets.
  struct MoverCount {
    int id = 0;
    std::string kind;
    std::size_t mesh_points = 0;
  };
  std::vector<MoverCount> mesh_points_by_mover;  // in id order, movers with points only
  // Mesh area within near_m of some mover box of a used frame, off the
  // static surface, but not within near_m of a box of the last used frame.
  // Points the back-end removed as moving (--removed), and how many of them
  // are on movers by the definition above.
  bool have_removed = false;
  std::size_t removed = 0, removed_on_movers = 0, removed_unknown = 0;
  double past_area_m2 = 0.0;
  double end_area_m2 = 0.0;  // the same near the movers' final boxes (excluded above)
  double seconds = 0.0;
};

// `map` may be empty (no point figures), `static_surface` null (no
// clearance test).
// `removed` (ids of points removed as moving) may be null.
MoversReport MoverFigures(const std::vector<MoverBox>& boxes, std::size_t first_frame,
                          std::size_t last_frame, const TriangleMesh& mesh,
                          const std::vector<MapUpdate>& map, const TriangleMesh* static_surface,
                          const MoverOptions& options,
                          const std::vector<PointId>* removed = nullptr);

// Point ids of a removed-points file ("update point_id x y z" lines, '#'
// comments; edgecarve-carving-drive --removed-out). Throws InputError.
// With `positions`, also their positions.
std::vector<PointId> ReadRemovedPointIds(const std::filesystem::path& path,
                                         std::vector<Eigen::Vector3d>* positions = nullptr);

// The camera image of one frame with the given world points drawn in red
// (those in front of the camera and inside the image), and a label. Throws
// InputError when the PNG cannot be written.
void WritePointsView(const std::vector<Eigen::Vector3d>& points_in_world,
                     const PinholeIntrinsics& intrinsics, const Rigid3d& camera_from_world,
                     const GrayImage* image, const std::string& label,
                     const std::filesystem::path& png_path);

}  // namespace edgecarve::eval
