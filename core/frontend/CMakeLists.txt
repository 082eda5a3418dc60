edgecarve_add_library(NAME edgecarve_frontend
  SRCS frontend_options.cc epipolar.cc triangulation.cc edge_chains.cc detectors.cc
       edge_point_frontend.cc frontend_tracking.cc frontend_keyframe.cc
  PUBLIC_LINK edgecarve_common Eigen3::Eigen
  PRIVATE_LINK opencv_core opencv_imgproc opencv_features2d opencv_video)
