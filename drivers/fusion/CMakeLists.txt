edgecarve_add_library(NAME edgecarve_fusion
  SRCS fusion_filter.cc fused_pose_source.cc log_replay.cc
  PUBLIC_LINK edgecarve_common edgecarve_driver_interface edgecarve_can edgecarve_gnss)
