edgecarve_add_test(NAME drivers/v4l2 SRCS v4l2_camera_test.cc LINK edgecarve_v4l2 TIMEOUT 60)

# The capture-device shim for LD_PRELOAD (platform-notes Appendix C).
add_library(fake_v4l2_shim SHARED fake_v4l2_shim.c)
target_link_libraries(fake_v4l2_shim PRIVATE dl Threads::Threads)
target_compile_options(fake_v4l2_shim PRIVATE -Wall -Wextra -Werror -O2)
set_target_properties(fake_v4l2_shim PROPERTIES C_STANDARD 11)

edgecarve_add_test(NAME drivers/v4l2_shim SRCS v4l2_shim_test.cc
  LINK edgecarve_v4l2 opencv_core opencv_imgcodecs dl TIMEOUT 60)
target_compile_definitions(test_drivers_v4l2_shim PRIVATE
  FAKE_V4L2_SHIM_PATH="$<TARGET_FILE:fake_v4l2_shim>")
add_dependencies(test_drivers_v4l2_shim fake_v4l2_shim)
if(TARGET edgecarve-sim)  # frames of a generated drive (tests/drivers/pixel/drive_frames.h)
  add_dependencies(test_drivers_v4l2_shim edgecarve-sim)
endif()
