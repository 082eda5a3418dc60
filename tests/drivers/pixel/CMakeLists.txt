edgecarve_add_test(NAME drivers/pixel SRCS pixel_format_test.cc
  LINK edgecarve_pixel opencv_core opencv_imgcodecs TIMEOUT 60)
