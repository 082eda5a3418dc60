# GigE Vision through Aravis 0.8 (libaravis-dev; its .pc needs libusb-1.0-0-dev and zlib1g-dev).
pkg_check_modules(ARAVIS REQUIRED IMPORTED_TARGET GLOBAL aravis-0.8)
edgecarve_add_library(NAME edgecarve_aravis
  SRCS aravis_camera.cc
  PUBLIC_LINK edgecarve_common edgecarve_driver_interface edgecarve_pixel
  PRIVATE_LINK PkgConfig::ARAVIS)
