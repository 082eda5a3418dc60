edgecarve_add_test(NAME drivers/fusion SRCS fusion_filter_test.cc kitti_fusion_test.cc
  fused_pose_source_test.cc log_replay_test.cc
  LINK edgecarve_fusion edgecarve_replay util TIMEOUT 120)
target_compile_definitions(test_drivers_fusion PRIVATE EDGECARVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
