edgecarve_add_test(NAME daemon/config SRCS config_test.cc LINK edgecarve_daemon)
target_compile_definitions(test_daemon_config PRIVATE EDGECARVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
edgecarve_add_test(NAME daemon/queues SRCS spsc_ring_test.cc frame_queue_test.cc pose_track_test.cc
  LINK edgecarve_daemon LABELS threads)
edgecarve_add_test(NAME daemon/budget SRCS budget_test.cc LINK edgecarve_daemon)
edgecarve_add_test(NAME daemon/core_loop SRCS core_loop_test.cc LINK edgecarve_daemon
  LABELS threads)
edgecarve_add_test(NAME daemon/snapshots SRCS snapshot_test.cc LINK edgecarve_daemon
  LABELS threads)
edgecarve_add_test(NAME daemon/server SRCS server_test.cc
  LINK edgecarve_daemon edgecarve_query_client opencv_core opencv_imgcodecs LABELS threads)
edgecarve_add_test(NAME daemon/systemd_units SRCS systemd_units_test.cc LINK edgecarve_daemon)
target_compile_definitions(test_daemon_systemd_units PRIVATE
  EDGECARVE_TEST_BINARY_DIR="${PROJECT_BINARY_DIR}")
add_dependencies(test_daemon_systemd_units edgecarved edgecarvectl)
if(EDGECARVE_MAN_ENABLED)
  target_compile_definitions(test_daemon_systemd_units PRIVATE EDGECARVE_MAN_ENABLED)
  add_dependencies(test_daemon_systemd_units man_pages)
endif()
edgecarve_add_test(NAME daemon/state SRCS state_test.cc LINK edgecarve_daemon)
edgecarve_add_test(NAME daemon/recorder SRCS recorder_test.cc LINK edgecarve_daemon
  LABELS threads)
