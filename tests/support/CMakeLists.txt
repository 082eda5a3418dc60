# Test-only generators shared by test suites (linked by tests, never by a
# library or program of the tree).
edgecarve_add_library(NAME edgecarve_test_scenes
  SRCS synthetic_scene.cc
  PUBLIC_LINK edgecarve_common Eigen3::Eigen)
