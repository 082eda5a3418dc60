edgecarve_backend_option(nmea_log "GNSS from an NMEA log replayed on the daemon clock")
edgecarve_add_backend(NAME nmea_log SRCS nmea_log_backend.cc LINK edgecarve_fusion)
