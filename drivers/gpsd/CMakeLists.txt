edgecarve_backend_option(gpsd "GNSS fixes from gpsd")
edgecarve_add_backend(NAME gpsd SRCS gpsd_backend.cc LINK edgecarve_gnss)
