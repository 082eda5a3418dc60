edgecarve_backend_option(v4l2 "V4L2 capture cameras")
if(NOT EDGECARVE_WITH_V4L2)
  return()
endif()
edgecarve_add_library(NAME edgecarve_v4l2
  SRCS v4l2_io.cc v4l2_camera.cc
  PUBLIC_LINK edgecarve_common edgecarve_driver_interface edgecarve_pixel)
edgecarve_add_backend(NAME v4l2 SRCS v4l2_backend.cc LINK edgecarve_v4l2)
