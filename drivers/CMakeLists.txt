# drivers: sources of frames and poses. Libraries shared by several
# backends first (the interfaces, pixel conversion, the GNSS, CAN and fusion
# code), then the backends.
add_subdirectory(interface)
add_subdirectory(pixel)
add_subdirectory(can)
add_subdirectory(gnss)
add_subdirectory(fusion)
add_subdirectory(registry)

# Every backend the daemon can be configured with, one folder each
# (cmake/EdgecarveBackends.cmake, docs/DEVELOPING.md "Backends"): adding a
# backend is its folder plus its name here. EDGECARVE_WITH_<NAME> turns one
# off; `edgecarved --version` lists those built.
set(EDGECARVE_BACKENDS
  replay       # recorded drives (always useful: tests and the demo use it)
  v4l2         # V4L2 cameras
  aravis       # GigE Vision cameras (on when aravis-0.8 is found)
  gpsd         # GNSS through gpsd
  nmea         # GNSS from an NMEA serial device
  nmea_log     # GNSS from an NMEA log on the daemon clock
  socketcan    # CAN odometry from a SocketCAN interface
  candump_log  # CAN odometry from a candump log on the daemon clock
)
foreach(backend IN LISTS EDGECARVE_BACKENDS)
  add_subdirectory(${backend})
endforeach()
edgecarve_write_backend_list()
