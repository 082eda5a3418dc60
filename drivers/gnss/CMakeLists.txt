edgecarve_add_library(NAME edgecarve_gnss
  SRCS nmea.cc line_reader.cc line_fix_stream.cc nmea_serial.cc gpsd.cc enu_frame.cc gnss_pose_source.cc
  PUBLIC_LINK edgecarve_common edgecarve_driver_interface
  PRIVATE_LINK nlohmann_json::nlohmann_json ${GeographicLib_LIBRARIES})
target_include_directories(edgecarve_gnss PRIVATE ${GeographicLib_INCLUDE_DIRS})
