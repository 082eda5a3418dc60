#include "tools/sim/materials.h"

#include <algorithm>
#include <cmath>

#include "tools/sim/random.h"

namespace edgecarve::sim {
namespace {

constexpr double kMinFootprint = 1e-4;  // m; keeps the box filter finite

// Fraction of [x - w/2, x + w/2] inside [a, b].
inline double Coverage(double x, double w, double a, double b) {
  const double lo = std::max(x - 0.5 * w, a);
  const double hi = std::min(x + 0.5 * w, b);
  return hi > lo ? (hi - lo) / w : 0.0;
}

// Same for the pulses [a, b] + k * period; the duty cycle once the footprint
// spans a whole period.
inline double PeriodicCoverage(double x, double w, double a, double b, double period) {
  const double duty = (b - a) / period;
  if (w >= period) return duty;
  const double local = x - std::floor(x / period) * period;
  const double c = Coverage(local, w, a, b) + Coverage(local, w, a - period, b - period) +
                   Coverage(local, w, a + period, b + period);
  return std::min(c, 1.0);
}

inline double Mix(double a, double b, double t) { return a + (b - a) * t; }

// Albedo with value noise, faded out when the footprint exceeds the lattice.
inline double Noisy(const Material& m, double u, double v, double fu, double fv) {
  if (m.noise_amplitude <= 0.0f) return m.albedo;
  const double scale = m.noise_scale_m;
  const double fade = 1.0 - std::max(fu, fv) / scale;
  if (fade <= 0.0) return m.albedo;
  const double n = ValueNoise(u / scale, v / scale, m.seed);
  return m.albedo * (1.0 + m.noise_amplitude * fade * n);
}

double Facade(const Material& m, double u, double v, double fu, double fv) {
  const double wall = Noisy(m, u, v, fu, fv);
  const double ground = m.param[0], floor_h = m.param[1], column = m.param[2];
  const double ww = m.param[3], wh = m.param[4], sill = m.param[5], glass = m.param[6];
  const double door_u = m.param[7];
  constexpr double kFrame = 0.08, kFrameAlbedo = 0.85;
  if (v >= ground) {
    const double a = 0.5 * (column - ww), b = a + ww;
    const double vf = v - ground;
    const double outer_u = PeriodicCoverage(u, fu, a, b, column);
    const double outer_v = PeriodicCoverage(vf, fv, sill, sill + wh, floor_h);
    const double inner_u = PeriodicCoverage(u, fu, a + kFrame, b - kFrame, column);
    const double inner_v = PeriodicCoverage(vf, fv, sill + kFrame, sill + wh - kFrame, floor_h);
    const double outer = outer_u * outer_v;
    const double inner = inner_u * inner_v;
    // Mullion: a vertical bar through the middle of each window.
    const double mullion =
        PeriodicCoverage(u, fu, 0.5 * column - 0.03, 0.5 * column + 0.03, column);
    const double local_v = vf - std::floor(vf / floor_h) * floor_h - sill;
    const double sky_reflection = glass * (0.6 + 0.8 * std::clamp(local_v / wh, 0.0, 1.0));
    const double pane = Mix(sky_reflection, kFrameAlbedo, mullion);
    return wall * (1.0 - outer) + kFrameAlbedo * (outer - inner) + pane * inner;
  }
  // Ground floor: shop windows in every column except the door's.
  double albedo = wall;
  const double shop_top = ground - 0.7;
  const double shop_u = PeriodicCoverage(u, fu, 0.12 * column, 0.88 * column, column);
  const double shop_v = Coverage(v, fv, 0.6, shop_top);
  const bool door_column = door_u >= 0.0 && std::floor(u / column) == std::floor(door_u / column);
  if (!door_column) {
    albedo = Mix(albedo, glass * 1.3, shop_u * shop_v);
  } else {
    const double door_outer =
        Coverage(u, fu, door_u - 0.75, door_u + 0.75) * Coverage(v, fv, -1.0, 2.45);
    const double door_inner =
        Coverage(u, fu, door_u - 0.62, door_u + 0.62) * Coverage(v, fv, -1.0, 2.32);
    albedo = albedo * (1.0 - door_outer) + 0.7 * (door_outer - door_inner) + 0.12 * door_inner;
  }
  return albedo;
}

double Road(const Material& m, double u, double v, double fu, double fv) {
  double asphalt = Noisy(m, u, v, fu, fv);
  // Coarse patches of older asphalt.
  if (fu < 1.0 && fv < 1.0) asphalt *= 1.0 + 0.12 * ValueNoise(u / 2.5, v / 2.5, m.seed ^ 77u);
  constexpr double kLine = 0.15, kDash = 3.0, kPeriod = 9.0, kPaint = 0.8;
  const double h = 0.5 * kLine;
  const double edge =
      Coverage(v, fv, RoadLayout::kRightEdgeLine - h, RoadLayout::kRightEdgeLine + h) +
      Coverage(v, fv, RoadLayout::kLeftEdgeLine - h, RoadLayout::kLeftEdgeLine + h);
  const double centre = Coverage(v, fv, RoadLayout::kCentreLine - h, RoadLayout::kCentreLine + h) *
                        PeriodicCoverage(u, fu, 0.0, kDash, kPeriod);
  return Mix(asphalt, kPaint, std::min(1.0, edge + centre));
}

double Paving(const Material& m, double u, double v, double fu, double fv) {
  const double slab = m.param[0];
  constexpr double kJoint = 0.015;
  const double base = Noisy(m, u, v, fu, fv);
  const double ju = PeriodicCoverage(u, fu, 0.0, kJoint, slab);
  const double jv = PeriodicCoverage(v, fv, 0.0, kJoint, slab);
  const double joint = 1.0 - (1.0 - ju) * (1.0 - jv);
  return Mix(base, 0.55 * m.albedo, joint);
}

double Sign(const Material& m, double u, double v, double fu, double fv) {
  constexpr double kCellU = 0.32, kCellV = 0.42, kMargin = 0.15;
  const double board_h = m.param[0];
  double albedo = m.albedo;
  if (v < kMargin || v > board_h - kMargin || u < kMargin) return albedo;
  const double cu = std::floor((u - kMargin) / kCellU);
  const double cv = std::floor((v - kMargin) / kCellV);
  const double lu = u - kMargin - cu * kCellU;
  const double lv = v - kMargin - cv * kCellV;
  const bool letter = (Mix64(m.seed ^ static_cast<std::uint64_t>(cu * 131 + cv)) & 3u) != 0;
  if (!letter || fu > kCellU || fv > kCellV) return letter ? albedo * 0.6 : albedo;
  const double ink = Coverage(lu, fu, 0.05, kCellU - 0.05) * Coverage(lv, fv, 0.06, kCellV - 0.06);
  return Mix(albedo, 0.1, ink);
}

}  // namespace

void SetFacadeLayout(const FacadeLayout& layout, Material* material) {
  material->pattern = Pattern::kFacade;
  material->param = {layout.ground_floor_m, layout.floor_m, layout.column_m,     layout.window_w_m,
                     layout.window_h_m,     layout.sill_m,  layout.glass_albedo, layout.door_u_m};
}

float ShadeMaterial(const Material& material, double u, double v, double fu, double fv) {
  fu = std::max(fu, kMinFootprint);
  fv = std::max(fv, kMinFootprint);
  double albedo = material.albedo;
  switch (material.pattern) {
    case Pattern::kPlain:
    case Pattern::kFoliage:
      albedo = Noisy(material, u, v, fu, fv);
      break;
    case Pattern::kFacade:
      albedo = Facade(material, u, v, fu, fv);
      break;
    case Pattern::kRoad:
      albedo = Road(material, u, v, fu, fv);
      break;
    case Pattern::kPaving:
      albedo = Paving(material, u, v, fu, fv);
      break;
    case Pattern::kGlass:
      albedo = material.albedo *
               (0.6 + 0.8 * std::clamp(v / std::max(0.1f, material.param[0]), 0.0, 1.0));
      break;
    case Pattern::kSign:
      albedo = Sign(material, u, v, fu, fv);
      break;
  }
  return static_cast<float>(std::clamp(albedo, 0.0, 1.0));
}

}  // namespace edgecarve::sim
