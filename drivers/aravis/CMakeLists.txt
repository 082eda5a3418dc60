# GigE Vision through Aravis 0.8 (libaravis-dev; its .pc needs libusb-1.0-0-dev and zlib1g-dev).
# On by default when the package is found.
pkg_check_modules(ARAVIS QUIET IMPORTED_TARGET GLOBAL aravis-0.8)
edgecarve_backend_option(aravis "GigE Vision cameras through Aravis 0.8" DEFAULT ${ARAVIS_FOUND})
if(NOT EDGECARVE_WITH_ARAVIS)
  return()
endif()
if(NOT ARAVIS_FOUND)
  message(FATAL_ERROR "EDGECARVE_WITH_ARAVIS needs aravis-0.8 (libaravis-dev), or turn it off")
endif()
edgecarve_add_library(NAME edgecarve_aravis
  SRCS aravis_camera.cc
  PUBLIC_LINK edgecarve_common edgecarve_driver_interface edgecarve_pixel
  PRIVATE_LINK PkgConfig::ARAVIS)
edgecarve_add_backend(NAME aravis SRCS aravis_backend.cc LINK edgecarve_aravis)
