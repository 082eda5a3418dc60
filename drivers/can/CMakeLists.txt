edgecarve_add_library(NAME edgecarve_can
  SRCS dbc.cc candump_log.cc can_socket.cc can_odometry.cc can_input.cc
  PUBLIC_LINK edgecarve_common edgecarve_driver_interface)
