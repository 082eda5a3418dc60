// Procedural albedo of the scene materials, box-filtered over the pixel
// footprint so that texture edges (window frames, lane markings, slab
// joints) are anti-aliased analytically and only geometric edges need
// supersampling.
#pragma once

#include "tools/sim/scene.h"

namespace edgecarve::sim {

// Albedo in [0, 1] at texture coordinates (u, v) metres, for a pixel whose
// footprint spans (fu, fv) metres along u and v.
float ShadeMaterial(const Material& material, double u, double v, double fu, double fv);

// Parameters of Pattern::kFacade, in Material::param order.
struct FacadeLayout {
  float ground_floor_m;  // height of the ground floor
  float floor_m;         // height of the upper floors
  float column_m;        // window column spacing
  float window_w_m;
  float window_h_m;
  float sill_m;  // window bottom above its floor
  float glass_albedo;
  float door_u_m;  // door centre along the facade; < 0 for none
};
void SetFacadeLayout(const FacadeLayout& layout, Material* material);

// Road layout (lateral offsets to the left of the ego lane's centre line), m.
struct RoadLayout {
  static constexpr double kLaneWidth = 3.5;
  static constexpr double kRightEdgeLine = -1.75;
  static constexpr double kCentreLine = 1.75;
  static constexpr double kLeftEdgeLine = 5.25;
  static constexpr double kRightKerb = -4.0;  // parking strip 2.25 m beyond the edge line
  static constexpr double kLeftKerb = 7.5;
  static constexpr double kKerbWidth = 0.15;
  static constexpr double kKerbHeight = 0.12;
  static constexpr double kSidewalkWidth = 3.0;
};

}  // namespace edgecarve::sim
