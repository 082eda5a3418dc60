edgecarve_backend_option(socketcan "CAN odometry from a SocketCAN interface")
edgecarve_add_backend(NAME socketcan SRCS socketcan_backend.cc LINK edgecarve_can)
