// Moving objects of the synthetic drive (dynamic, never in gt_mesh.ply):
// the oncoming car of --moving-car and, with --traffic, a set of movers on
// typical street paths. Their poses are a closed-form function of the drive
// time and the ego vehicle's arc length, so a seed gives the same traffic on
// every run, and every frame's boxes are written to movers.txt as ground
// truth (docs/SIM.md, "Movers ground truth").
//
// Single-threaded, owned by the Simulator.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/common/time.h"
#include "tools/sim/lidar.h"
#include "tools/sim/path.h"
#include "tools/sim/scene.h"

namespace edgecarve::sim {

enum class MoverKind : std::uint8_t { kCar, kPedestrian };

// How a mover moves: along the path (lateral offset from the ego lane's
// centre) or across it at a fixed arc length.
enum class MoverPath : std::uint8_t {
  kOncoming,       // toward the ego vehicle, reappearing every `cycle_m` of closing distance
  kSameDirection,  // ahead of (faster) or overtaken by (slower) the ego vehicle, cyclic
  kCrossing,       // across the road at crossings every `cycle_m` of path
};

struct MoverSpec {
  std::string name;
  MoverKind kind = MoverKind::kCar;
  MoverPath path = MoverPath::kOncoming;
  double speed_mps = 8.0;  // along its own direction of travel
  double lateral_m = 0;    // offset left of the ego lane centre (along-path movers), m
  double phase_m = 0;      // where it is at the start (meaning depends on `path`), m
  double cycle_m = 160;    // period of reappearance, m
  double span_m = 0;       // crossing movers: lateral extent of the crossing, m (both sides)
};

// A mover's box at one instant: centre of the bounding box, heading (yaw of
// its forward axis, ENU, counter-clockwise from east) and size along its
// forward, left and up axes. Absent movers are not listed.
struct MoverBox {
  int id = 0;
  MoverKind kind = MoverKind::kCar;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double yaw_rad = 0;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
};

class Traffic {
 public:
  // oncoming_only: just the --moving-car oncoming car (the drive without
  // --traffic is unchanged by it); else the full traffic set.
  Traffic(std::uint64_t seed, bool oncoming_only, double ground_z, double ego_speed_mps);

  // Places every mover at drive time tau (s), the ego vehicle at arc length
  // s_ego. Builds the lidar BVHs when `lidar`.
  void Place(Path& path, double tau, double s_ego, bool lidar);

  std::size_t size() const { return movers_.size(); }
  bool Present(std::size_t i) const { return movers_[i].present; }
  const SceneMesh& World(std::size_t i) const { return movers_[i].world; }
  const Bvh& WorldBvh(std::size_t i) const { return movers_[i].bvh; }
  // Boxes of the present movers at the last Place.
  std::vector<MoverBox> Boxes() const;
  static const char* KindName(MoverKind kind) {
    return kind == MoverKind::kCar ? "car" : "pedestrian";
  }

 private:
  struct Mover {
    MoverSpec spec;
    SceneMesh local;          // x forward, y left, z up, base on the ground at the origin
    Eigen::AlignedBox3d box;  // of `local`
    SceneMesh world;
    Bvh bvh;
    bool present = false;
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();
    double yaw = 0;
  };
  std::vector<Mover> movers_;
  double ground_z_;
  double ego_speed_;
};

// movers.txt, the movers' ground truth (format in docs/SIM.md): one line per
// present mover per frame. Throws InputError naming the file on I/O failure.
class MoversWriter {
 public:
  explicit MoversWriter(const std::filesystem::path& path);
  void Add(int frame, TimestampNs t, const std::vector<MoverBox>& boxes);
  void Finish();

 private:
  std::filesystem::path path_;
  std::ofstream out_;
};

}  // namespace edgecarve::sim
