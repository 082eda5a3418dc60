#include "tools/sim/objects.h"

#include <algorithm>
#include <cmath>

#include "tools/sim/materials.h"

namespace edgecarve::sim {
namespace {

Material Plain(float albedo, float noise, float scale, float reflectance, Rng& rng) {
  Material m;
  m.pattern = Pattern::kPlain;
  m.albedo = albedo;
  m.noise_amplitude = noise;
  m.noise_scale_m = scale;
  m.reflectance = reflectance;
  m.seed = static_cast<std::uint32_t>(rng.Next());
  return m;
}

std::array<std::uint32_t, 6> AllFaces(std::uint32_t m) { return {m, m, m, m, m, m}; }

}  // namespace

void AddBuilding(SceneMesh* mesh, const Eigen::Vector3d& corner, const Eigen::Matrix3d& axes,
                 const BuildingShape& shape, Rng& rng) {
  const Eigen::Vector3d ex = axes.col(0), ey = axes.col(1), ez = axes.col(2);
  mesh->BeginPart();

  Material wall = Plain(static_cast<float>(rng.Uniform(0.35, 0.75)), 0.12f, 0.08f,
                        static_cast<float>(rng.Uniform(0.2, 0.5)), rng);
  FacadeLayout layout{};
  layout.ground_floor_m = static_cast<float>(shape.ground_floor);
  layout.floor_m = static_cast<float>(shape.floor);
  const int columns =
      std::max(1, static_cast<int>(std::lround(shape.width / rng.Uniform(2.2, 3.2))));
  layout.column_m = static_cast<float>(shape.width / columns);
  layout.window_w_m = static_cast<float>(layout.column_m * rng.Uniform(0.42, 0.62));
  layout.window_h_m = static_cast<float>(shape.floor * rng.Uniform(0.42, 0.55));
  layout.sill_m =
      static_cast<float>(std::min(rng.Uniform(0.75, 1.0), shape.floor - layout.window_h_m - 0.35));
  layout.glass_albedo = static_cast<float>(rng.Uniform(0.07, 0.2));
  layout.door_u_m =
      rng.Bernoulli(0.85)
          ? static_cast<float>(layout.column_m * (rng.UniformInt(0, columns - 1) + 0.5))
          : -1.0f;
  SetFacadeLayout(layout, &wall);
  const std::uint32_t facade = mesh->AddMaterial(wall);
  const std::uint32_t roof = mesh->AddMaterial(Plain(0.2f, 0.2f, 0.3f, 0.15f, rng));
  const double height = shape.Height();
  AddBox(mesh, corner, axes, Eigen::Vector3d(shape.width, shape.depth, height),
         {facade, facade, facade, facade, roof, kNoFace});

  // Horizontal ledges at floor lines and a cornice: strong near-horizontal
  // 3D edges that cast their own depth discontinuity.
  const std::uint32_t trim = mesh->AddMaterial(
      Plain(static_cast<float>(std::min(0.95, wall.albedo * rng.Uniform(1.1, 1.4))), 0.05f, 0.1f,
            0.4f, rng));
  const std::array<std::uint32_t, 6> trim_faces = {trim, trim, kNoFace, trim, trim, trim};
  if (rng.Bernoulli(0.65)) {
    const double protrusion = rng.Uniform(0.12, 0.25);
    const double thickness = rng.Uniform(0.12, 0.2);
    for (int f = 0; f < shape.floors - 1; ++f) {
      const double z = shape.ground_floor + f * shape.floor - thickness;
      AddBox(mesh, corner - protrusion * ey + z * ez, axes,
             Eigen::Vector3d(shape.width, protrusion, thickness), trim_faces);
    }
  }
  const double cornice = rng.Uniform(0.2, 0.4);
  AddBox(mesh, corner - cornice * ey + (height - cornice) * ez, axes,
         Eigen::Vector3d(shape.width, cornice, cornice), trim_faces);

  // Shop sign over the ground floor.
  if (shape.width > 4.0 && rng.Bernoulli(0.6)) {
    const double w = rng.Uniform(2.0, std::min(7.0, shape.width - 1.5));
    const double h = rng.Uniform(0.5, 0.65);
    const double x0 = rng.Uniform(0.5, shape.width - w - 0.5);
    Material sign;
    sign.pattern = Pattern::kSign;
    sign.albedo = static_cast<float>(rng.Uniform(0.7, 0.95));
    sign.reflectance = 0.8f;
    sign.seed = static_cast<std::uint32_t>(rng.Next());
    sign.param[0] = static_cast<float>(h);
    const std::uint32_t board = mesh->AddMaterial(sign);
    const std::uint32_t edge = mesh->AddMaterial(Plain(0.3f, 0.0f, 1.0f, 0.5f, rng));
    AddBox(mesh, corner + x0 * ex - 0.1 * ey + (shape.ground_floor - 0.68) * ez, axes,
           Eigen::Vector3d(w, 0.1, h), {edge, edge, kNoFace, board, edge, edge});
  }
  mesh->EndPart();
}

void AddCar(SceneMesh* mesh, const Eigen::Vector3d& base, const Eigen::Matrix3d& axes, Rng& rng) {
  const Eigen::Vector3d ex = axes.col(0), ey = axes.col(1), ez = axes.col(2);
  mesh->BeginPart();
  const double length = rng.Uniform(3.9, 4.8);
  const double width = rng.Uniform(1.7, 1.85);
  const double body_top = rng.Uniform(0.95, 1.05);
  const double roof = rng.Uniform(1.4, 1.55);
  const double wheel_r = 0.32;
  const float paint = static_cast<float>(rng.Uniform(0.08, 0.85));
  const std::uint32_t body = mesh->AddMaterial(Plain(paint, 0.03f, 0.2f, 0.6f, rng));
  Material glass_m;
  glass_m.pattern = Pattern::kGlass;
  glass_m.albedo = static_cast<float>(rng.Uniform(0.06, 0.14));
  glass_m.reflectance = 0.1f;
  glass_m.param[0] = static_cast<float>(roof - body_top);
  const std::uint32_t glass = mesh->AddMaterial(glass_m);
  const std::uint32_t roof_m = mesh->AddMaterial(Plain(paint, 0.03f, 0.2f, 0.6f, rng));
  const std::uint32_t tyre = mesh->AddMaterial(Plain(0.05f, 0.1f, 0.05f, 0.05f, rng));
  const std::uint32_t lamp = mesh->AddMaterial(Plain(0.9f, 0.0f, 1.0f, 0.9f, rng));

  const Eigen::Vector3d lower_corner = base - 0.5 * length * ex - 0.5 * width * ey + 0.28 * ez;
  AddBox(mesh, lower_corner, axes, Eigen::Vector3d(length, width, body_top - 0.28),
         {body, body, body, body, body, body});
  const double cabin_length = length * rng.Uniform(0.48, 0.58);
  const double cabin_back = -0.5 * length + length * rng.Uniform(0.15, 0.25);
  const double inset = 0.1;
  AddBox(mesh, base + cabin_back * ex - (0.5 * width - inset) * ey + body_top * ez, axes,
         Eigen::Vector3d(cabin_length, width - 2 * inset, roof - body_top),
         {glass, glass, glass, glass, roof_m, kNoFace});
  // Head and tail lamps: small bright boxes on the front and back faces.
  for (const double side : {-1.0, 1.0}) {
    const Eigen::Vector3d lateral = (side * (0.5 * width - 0.35) - 0.15) * ey;
    AddBox(mesh, base + 0.5 * length * ex + lateral + 0.7 * ez, axes,
           Eigen::Vector3d(0.02, 0.3, 0.12), {lamp, kNoFace, lamp, lamp, lamp, lamp});
    AddBox(mesh, base - (0.5 * length + 0.02) * ex + lateral + 0.7 * ez, axes,
           Eigen::Vector3d(0.02, 0.3, 0.12), {kNoFace, lamp, lamp, lamp, lamp, lamp});
  }
  // Wheels: prisms along the lateral axis, capped on the outside, slightly
  // proud of the body.
  Eigen::Matrix3d left_axes, right_axes;
  left_axes << ez, ex, ey;    // axis +y
  right_axes << ex, ez, -ey;  // axis -y
  for (const double fx : {-1.0, 1.0}) {
    const double x = fx * (0.5 * length - 0.75);
    for (const double side : {-1.0, 1.0}) {
      const Eigen::Vector3d outer = base + x * ex + side * (0.5 * width + 0.02) * ey + wheel_r * ez;
      const Eigen::Vector3d start = outer - side * 0.24 * ey;
      AddCylinder(mesh, start, side > 0 ? left_axes : right_axes, wheel_r, 0.24, 10, tyre, true);
    }
  }
  mesh->EndPart();
}

void AddTree(SceneMesh* mesh, const Eigen::Vector3d& base, Rng& rng) {
  mesh->BeginPart();
  const std::uint32_t bark = mesh->AddMaterial(Plain(0.22f, 0.35f, 0.05f, 0.3f, rng));
  Material leaves = Plain(static_cast<float>(rng.Uniform(0.12, 0.22)), 0.65f, 0.22f, 0.35f, rng);
  leaves.pattern = Pattern::kFoliage;
  const std::uint32_t crown = mesh->AddMaterial(leaves);
  const double trunk = rng.Uniform(2.2, 3.0);
  const double rx = rng.Uniform(1.2, 2.0);
  const double rz = rng.Uniform(1.5, 2.5);
  AddCylinder(mesh, base, Eigen::Matrix3d::Identity(), rng.Uniform(0.12, 0.2), trunk + 0.5 * rz, 7,
              bark, false);
  AddEllipsoid(mesh, base + Eigen::Vector3d(0, 0, trunk + rz), rx, rz, 6, 9, crown);
  mesh->EndPart();
}

void AddLampPost(SceneMesh* mesh, const Eigen::Vector3d& base, const Eigen::Vector3d& toward_road,
                 Rng& rng) {
  mesh->BeginPart();
  const std::uint32_t metal = mesh->AddMaterial(Plain(0.4f, 0.05f, 0.2f, 0.5f, rng));
  const std::uint32_t head = mesh->AddMaterial(Plain(0.8f, 0.0f, 1.0f, 0.7f, rng));
  const double height = rng.Uniform(5.5, 7.0);
  const double radius = 0.08;
  AddCylinder(mesh, base, Eigen::Matrix3d::Identity(), radius, height, 6, metal, true);
  Eigen::Matrix3d axes;
  axes.col(0) = toward_road;
  axes.col(2) = Eigen::Vector3d::UnitZ();
  axes.col(1) = axes.col(2).cross(axes.col(0));
  const double arm = rng.Uniform(1.2, 1.8);
  AddBox(mesh, base + Eigen::Vector3d(0, 0, height - 0.12) - 0.05 * axes.col(1), axes,
         Eigen::Vector3d(arm, 0.1, 0.08), AllFaces(metal));
  AddBox(mesh, base + arm * axes.col(0) + Eigen::Vector3d(0, 0, height - 0.3) - 0.2 * axes.col(1),
         axes, Eigen::Vector3d(0.6, 0.4, 0.2), {metal, metal, metal, metal, metal, head});
  if (rng.Bernoulli(0.4)) {
    // A traffic sign facing the road.
    Material sign;
    sign.pattern = Pattern::kSign;
    sign.albedo = 0.9f;
    sign.reflectance = 0.95f;
    sign.seed = static_cast<std::uint32_t>(rng.Next());
    sign.param[0] = 0.6f;
    const std::uint32_t board = mesh->AddMaterial(sign);
    AddBox(mesh, base + 0.1 * axes.col(0) - 0.3 * axes.col(1) + Eigen::Vector3d(0, 0, 2.2), axes,
           Eigen::Vector3d(0.03, 0.6, 0.6), {board, metal, metal, metal, metal, metal});
  }
  mesh->EndPart();
}

}  // namespace edgecarve::sim
