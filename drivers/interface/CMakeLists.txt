edgecarve_add_library(NAME edgecarve_driver_interface
  SRCS camera_source.cc
  PUBLIC_LINK edgecarve_common)
