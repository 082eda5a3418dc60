edgecarve_add_test(NAME drivers/can SRCS dbc_test.cc golden_test.cc can_odometry_test.cc
  can_socket_test.cc LINK edgecarve_can TIMEOUT 60)
target_compile_definitions(test_drivers_can PRIVATE EDGECARVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
