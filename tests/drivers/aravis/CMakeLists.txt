# Runs in its own network namespace (the test unshares itself before main).
edgecarve_add_test(NAME drivers/aravis SRCS aravis_camera_test.cc
  LINK edgecarve_aravis PkgConfig::ARAVIS opencv_core opencv_imgcodecs TIMEOUT 120 LABELS gige)
if(TARGET edgecarve-sim)  # frames of a generated drive (tests/drivers/pixel/drive_frames.h)
  add_dependencies(test_drivers_aravis edgecarve-sim)
endif()
