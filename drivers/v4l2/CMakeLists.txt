edgecarve_add_library(NAME edgecarve_v4l2
  SRCS v4l2_io.cc v4l2_camera.cc
  PUBLIC_LINK edgecarve_common edgecarve_driver_interface edgecarve_pixel)
