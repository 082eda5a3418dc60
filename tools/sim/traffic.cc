#include "tools/sim/traffic.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>

#include "core/common/error.h"
#include "tools/sim/materials.h"
#include "tools/sim/objects.h"
#include "tools/sim/random.h"

namespace edgecarve::sim {
namespace {

// The --moving-car car: what the drives without --traffic always had.
MoverSpec OncomingCar() {
  MoverSpec s;
  s.name = "oncoming car";
  s.path = MoverPath::kOncoming;
  s.speed_mps = 8.0;
  s.lateral_m = RoadLayout::kLaneWidth;
  s.phase_m = 40.0;   // 80 m ahead at the start
  s.cycle_m = 160.0;  // reappears 120 m ahead after passing 40 m behind
  return s;
}

// The full set: along the line of sight (the worst case for a front-end,
// whose epipolar test cannot see it), across it, and a pedestrian.
std::vector<MoverSpec> TrafficSet(double ego_speed) {
  std::vector<MoverSpec> set = {OncomingCar()};
  MoverSpec a;
  a.name = "car ahead, slowly pulling away";
  a.path = MoverPath::kSameDirection;
  a.speed_mps = ego_speed + 1.5;
  a.lateral_m = 0.0;
  a.phase_m = 12.0;  // 12 m ahead at the start
  a.cycle_m = 150.0;
  set.push_back(a);
  MoverSpec b = a;
  b.name = "car ahead, pulling away fast";
  b.speed_mps = ego_speed + 4.0;
  b.phase_m = 30.0;
  set.push_back(b);
  MoverSpec c;
  c.name = "crossing car";
  c.path = MoverPath::kCrossing;
  c.speed_mps = 6.0;
  c.phase_m = 70.0;  // first crossing 70 m along the path, then every cycle
  c.cycle_m = 150.0;
  c.span_m = 9.0;
  set.push_back(c);
  MoverSpec p;
  p.name = "pedestrian on the right sidewalk, walking toward the vehicle";
  p.kind = MoverKind::kPedestrian;
  p.path = MoverPath::kOncoming;
  p.speed_mps = 1.4;
  p.lateral_m = RoadLayout::kRightKerb - RoadLayout::kKerbWidth - 1.2;
  p.phase_m = 60.0;
  p.cycle_m = 120.0;
  set.push_back(p);
  return set;
}

Material Flat(float albedo, float noise, float reflectance, Rng& rng) {
  Material m;
  m.pattern = Pattern::kPlain;
  m.albedo = albedo;
  m.noise_amplitude = noise;
  m.noise_scale_m = 0.1f;
  m.reflectance = reflectance;
  m.seed = static_cast<std::uint32_t>(rng.Next());
  return m;
}

// A pedestrian as boxes (legs, torso, head) with contrasting clothes, so
// that the edge-point front-end finds edges on it as on a real one.
void AddPedestrian(SceneMesh* mesh, Rng& rng) {
  const Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  mesh->BeginPart();
  const std::uint32_t trousers =
      mesh->AddMaterial(Flat(static_cast<float>(rng.Uniform(0.05, 0.3)), 0.05f, 0.3f, rng));
  const std::uint32_t coat =
      mesh->AddMaterial(Flat(static_cast<float>(rng.Uniform(0.5, 0.9)), 0.05f, 0.5f, rng));
  const std::uint32_t skin = mesh->AddMaterial(Flat(0.6f, 0.02f, 0.4f, rng));
  const std::array<std::uint32_t, 6> t = {trousers, trousers, trousers,
                                          trousers, trousers, kNoFace};
  AddBox(mesh, Eigen::Vector3d(-0.12, -0.2, 0.0), axes, Eigen::Vector3d(0.24, 0.16, 0.85), t);
  AddBox(mesh, Eigen::Vector3d(-0.12, 0.04, 0.0), axes, Eigen::Vector3d(0.24, 0.16, 0.85), t);
  AddBox(mesh, Eigen::Vector3d(-0.15, -0.25, 0.85), axes, Eigen::Vector3d(0.3, 0.5, 0.65),
         {coat, coat, coat, coat, coat, coat});
  AddBox(mesh, Eigen::Vector3d(-0.1, -0.1, 1.52), axes, Eigen::Vector3d(0.2, 0.2, 0.24),
         {skin, skin, skin, skin, skin, skin});
  mesh->EndPart();
}

}  // namespace

Traffic::Traffic(std::uint64_t seed, bool oncoming_only, double ground_z, double ego_speed_mps)
    : ground_z_(ground_z), ego_speed_(ego_speed_mps) {
  const std::vector<MoverSpec> specs =
      oncoming_only ? std::vector<MoverSpec>{OncomingCar()} : TrafficSet(ego_speed_mps);
  for (std::size_t i = 0; i < specs.size(); ++i) {
    movers_.emplace_back();
    Mover& m = movers_.back();
    m.spec = specs[i];
    // Mover 0 keeps the seed stream of the --moving-car car.
    Rng rng(i == 0 ? HashCombine(seed, 0xCA7) : HashCombine(HashCombine(seed, 0x7AFF1C), i));
    if (m.spec.kind == MoverKind::kCar) {
      AddCar(&m.local, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(), rng);
    } else {
      AddPedestrian(&m.local, rng);
    }
    m.box.setEmpty();
    for (const Eigen::Vector3d& v : m.local.vertices) m.box.extend(v);
  }
}

void Traffic::Place(Path& path, double tau, double s_ego, bool lidar) {
  for (Mover& m : movers_) {
    const MoverSpec& s = m.spec;
    double s_at = 0, lateral = s.lateral_m, ground = ground_z_;
    int turn = 0;  // forward axis: path tangent turned by turn x 90 degrees
    m.present = true;
    switch (s.path) {
      case MoverPath::kOncoming: {
        const double closing = ego_speed_ + s.speed_mps;
        s_at = s_ego + (s.cycle_m - 40.0) - std::fmod(closing * tau + s.phase_m, s.cycle_m);
        turn = 2;
        break;
      }
      case MoverPath::kSameDirection:
        s_at = s_ego + s.phase_m + std::fmod((s.speed_mps - ego_speed_) * tau, s.cycle_m);
        break;
      case MoverPath::kCrossing: {
        // Crossing k at arc length phase + k cycle: starts on the right when
        // the ego vehicle is 45 m before it.
        const double k = std::max(0.0, std::ceil((s_ego - s.phase_m - 5.0) / s.cycle_m));
        s_at = s.phase_m + k * s.cycle_m;
        const double since = (s_ego - (s_at - 45.0)) / ego_speed_;
        lateral = -s.span_m + s.speed_mps * since;
        turn = 1;
        m.present = since >= 0.0 && lateral <= s.span_m;
        break;
      }
    }
    if (s.kind == MoverKind::kPedestrian) ground += RoadLayout::kKerbHeight;
    if (!m.present) {
      m.world.Clear();
      continue;
    }
    const PathPoint p = path.At(s_at);
    // Exact quarter turns of the path's axes (no trigonometry of the
    // heading): the --moving-car car stays bit for bit what it was.
    Eigen::Vector2d forward = p.Tangent(), left = p.Left();
    for (int q = 0; q < turn; ++q) {
      const Eigen::Vector2d f = forward;
      forward = left;
      left = -f;
    }
    Eigen::Matrix3d axes;
    axes.col(0) = Eigen::Vector3d(forward.x(), forward.y(), 0.0);
    axes.col(1) = Eigen::Vector3d(left.x(), left.y(), 0.0);
    axes.col(2) = Eigen::Vector3d::UnitZ();
    const double yaw = std::atan2(forward.y(), forward.x());
    const Eigen::Vector2d at = p.Offset(lateral);
    m.origin = Eigen::Vector3d(at.x(), at.y(), ground);
    m.yaw = yaw;
    m.world = m.local;
    m.world.bounds.setEmpty();
    for (Eigen::Vector3d& v : m.world.vertices) v = m.origin + axes * v;
    for (ScenePart& part : m.world.parts) {
      part.box.setEmpty();
      for (std::uint32_t i = 0; i < part.num_vertices; ++i) {
        part.box.extend(m.world.vertices[part.first_vertex + i]);
      }
      m.world.bounds.extend(part.box);
    }
    if (lidar) m.bvh.Build(m.world);
  }
}

std::vector<MoverBox> Traffic::Boxes() const {
  std::vector<MoverBox> out;
  for (std::size_t i = 0; i < movers_.size(); ++i) {
    const Mover& m = movers_[i];
    if (!m.present) continue;
    MoverBox b;
    b.id = static_cast<int>(i);
    b.kind = m.spec.kind;
    b.yaw_rad = m.yaw;
    b.size = m.box.sizes();
    const Eigen::Vector3d c = m.box.center();
    const Eigen::Vector3d axis_x(std::cos(m.yaw), std::sin(m.yaw), 0.0);  // = the placed axes
    const Eigen::Vector3d axis_y(-std::sin(m.yaw), std::cos(m.yaw), 0.0);
    b.center = m.origin + c.x() * axis_x + c.y() * axis_y + c.z() * Eigen::Vector3d::UnitZ();
    out.push_back(b);
  }
  return out;
}

MoversWriter::MoversWriter(const std::filesystem::path& path)
    : path_(path), out_(path, std::ios::binary | std::ios::trunc) {
  if (!out_) throw InputError(path.string(), "cannot create: " + ErrnoText(errno));
  out_ << "# edgecarve-sim movers 1\n"
          "# frame time_ns id kind center_x center_y center_z yaw_rad length width height\n"
          "# world frame of gt_mesh.ply (m, rad); box axes: forward, left, up\n";
}

void MoversWriter::Add(int frame, TimestampNs t, const std::vector<MoverBox>& boxes) {
  char line[320];
  for (const MoverBox& b : boxes) {
    std::snprintf(line, sizeof line, "%d %lld %d %s %.4f %.4f %.4f %.6f %.4f %.4f %.4f\n", frame,
                  static_cast<long long>(t), b.id, Traffic::KindName(b.kind), b.center.x(),
                  b.center.y(), b.center.z(), b.yaw_rad, b.size.x(), b.size.y(), b.size.z());
    out_ << line;
  }
  if (!out_) throw InputError(path_.string(), "write failed");
}

void MoversWriter::Finish() {
  out_.close();
  if (!out_) throw InputError(path_.string(), "write failed");
}

}  // namespace edgecarve::sim
