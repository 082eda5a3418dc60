edgecarve_add_library(NAME edgecarve_eval
  SRCS distance.cc sampling.cc render.cc ground_truth.cc metrics.cc outputs.cc artifacts.cc
    free_space.cc free_space_pictures.cc movers.cc movers_picture.cc
  PUBLIC_LINK edgecarve_mesh edgecarve_replay edgecarve_common
  PRIVATE_LINK opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json CGAL::CGAL)
edgecarve_add_executable(NAME edgecarve-eval SRCS eval_main.cc LINK edgecarve_eval edgecarve_carving
  INSTALL)
