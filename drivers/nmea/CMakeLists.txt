edgecarve_backend_option(nmea "GNSS from an NMEA serial device")
edgecarve_add_backend(NAME nmea SRCS nmea_backend.cc LINK edgecarve_gnss)
