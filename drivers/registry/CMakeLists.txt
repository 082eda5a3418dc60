edgecarve_add_library(NAME edgecarve_backend_registry
  SRCS backend_registry.cc
  PUBLIC_LINK edgecarve_common edgecarve_driver_interface edgecarve_gnss edgecarve_can
              edgecarve_fusion)
