#include "core/frontend/frontend_options.h"

#include <gtest/gtest.h>

#include "core/common/options.h"

namespace edgecarve {
namespace {

TEST(FrontendOptionsTest, DefaultsAreValidAndFollowThePaper) {
  const FrontendOptions options;
  EXPECT_EQ(CheckMessage(options), "");
  EXPECT_EQ(options.keyframe_period, 5);
  EXPECT_EQ(options.edge_points.chain_step_px, 10);
  EXPECT_EQ(options.filters.max_epipolar_distance_px, 20.0);
  EXPECT_EQ(options.filters.min_displacement_px, 5.0);
  // l_min departs from the paper's T_k on purpose (frontend_options.h).
  EXPECT_EQ(options.filters.min_track_length, 2);
  EXPECT_EQ(options.estimation.max_iterations, 50);
  EXPECT_EQ(options.estimation.max_mean_reprojection_px, 2.0);
  EXPECT_EQ(options.estimation.max_range_m, 40.0);
}

TEST(FrontendOptionsTest, InvalidFieldsAreNamed) {
  FrontendOptions options;
  options.edge_points.blur_kernel_px = 4;
  EXPECT_NE(CheckMessage(options).find("edge_points.blur_kernel_px"), std::string::npos);
  options = FrontendOptions();
  options.klt.window_px = 20;
  EXPECT_NE(CheckMessage(options).find("klt.window_px"), std::string::npos);
  options = FrontendOptions();
  options.klt.predicted_max_level = options.klt.max_level + 1;
  EXPECT_NE(CheckMessage(options).find("klt.predicted_max_level"), std::string::npos);
  options = FrontendOptions();
  options.filters.min_track_length = 1;
  EXPECT_NE(CheckMessage(options).find("filters.min_track_length"), std::string::npos);
  options = FrontendOptions();
  options.filters.min_track_length = 4;
  options.filters.max_track_length = 3;
  EXPECT_NE(CheckMessage(options).find("max_track_length"), std::string::npos);
  options = FrontendOptions();
  options.estimation.min_depth_m = 50.0;
  EXPECT_NE(CheckMessage(options).find("estimation.min_depth_m"), std::string::npos);
  options = FrontendOptions();
  options.num_threads = 0;
  EXPECT_NE(CheckMessage(options).find("num_threads"), std::string::npos);
  options = FrontendOptions();
  options.estimation.along_edge_sigma_factor = 0.5;
  EXPECT_NE(CheckMessage(options).find("estimation.along_edge_sigma_factor"), std::string::npos);
  options = FrontendOptions();
  options.klt.forward_backward_along_edge_factor = 0.5;
  EXPECT_NE(CheckMessage(options).find("klt.forward_backward_along_edge_factor"),
            std::string::npos);
  options = FrontendOptions();
  options.corners.fast_threshold = 0;
  EXPECT_NE(CheckMessage(options).find("corners.fast_threshold"), std::string::npos);
}

}  // namespace
}  // namespace edgecarve
