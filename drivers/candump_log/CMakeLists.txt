edgecarve_backend_option(candump_log "CAN odometry from a candump log replayed on the daemon clock")
edgecarve_add_backend(NAME candump_log SRCS candump_log_backend.cc LINK edgecarve_fusion)
