edgecarve_add_test(NAME core/common SRCS time_test.cc pose_test.cc camera_test.cc
  LINK edgecarve_common)
