# The datasets are used by tools and tests whether or not the daemon can
# replay them.
edgecarve_add_library(NAME edgecarve_replay
  SRCS oxts.cc key_value_file.cc timestamps_file.cc kitti_raw.cc kitti_odometry.cc
    replay_dataset.cc recording.cc
  PUBLIC_LINK edgecarve_common edgecarve_driver_interface
  PRIVATE_LINK ${GeographicLib_LIBRARIES} opencv_imgcodecs opencv_core)
target_include_directories(edgecarve_replay SYSTEM PRIVATE ${GeographicLib_INCLUDE_DIRS})

edgecarve_backend_option(replay "recorded drives (--replay)")
edgecarve_add_backend(NAME replay SRCS replay_backend.cc LINK edgecarve_replay)
