edgecarve_add_test(NAME drivers/replay_unit SRCS oxts_test.cc kitti_raw_errors_test.cc
  LINK edgecarve_replay opencv_imgcodecs opencv_core)
edgecarve_add_test(NAME drivers/replay_kitti_sample SRCS kitti_sample_test.cc
  LINK edgecarve_replay opencv_video opencv_imgproc opencv_imgcodecs opencv_core ${GeographicLib_LIBRARIES})
edgecarve_add_test(NAME drivers/recording SRCS recording_test.cc
  LINK edgecarve_replay)
