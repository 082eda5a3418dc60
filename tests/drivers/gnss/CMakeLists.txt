edgecarve_add_test(NAME drivers/gnss SRCS nmea_test.cc gnss_stream_test.cc
  LINK edgecarve_gnss util TIMEOUT 60)
target_compile_definitions(test_drivers_gnss PRIVATE EDGECARVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
