edgecarve_add_library(NAME edgecarve_common
  SRCS time.cc error.cc options.cc camera.cc pose.cc geo.cc log.cc parallel.cc
  PUBLIC_LINK Eigen3::Eigen Threads::Threads)
