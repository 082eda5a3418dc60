edgecarve_add_library(NAME edgecarve_pixel
  SRCS pixel_format.cc
  PUBLIC_LINK edgecarve_common
  PRIVATE_LINK opencv_core opencv_imgproc opencv_imgcodecs)
