add_library(edgecarve_integration_support STATIC daemon_process.cc)
target_link_libraries(edgecarve_integration_support PUBLIC edgecarve_test_support edgecarve_common)
edgecarve_target_defaults(edgecarve_integration_support)

edgecarve_add_test(NAME integration/daemon_replay SRCS daemon_replay_test.cc
  LINK edgecarve_integration_support edgecarve_mesh nlohmann_json::nlohmann_json
  LABELS integration TIMEOUT 300)
edgecarve_add_test(NAME integration/daemon_record SRCS daemon_record_test.cc
  LINK edgecarve_integration_support edgecarve_mesh edgecarve_replay
  LABELS integration TIMEOUT 300)
add_dependencies(test_integration_daemon_record edgecarved edgecarve-sim)
edgecarve_add_test(NAME integration/daemon_notify SRCS notify_test.cc
  LINK edgecarve_integration_support LABELS integration TIMEOUT 120)
add_dependencies(test_integration_daemon_replay edgecarved edgecarvectl edgecarve-sim)
add_dependencies(test_integration_daemon_notify edgecarved edgecarve-sim)

# Live sources end to end: needs every backend it drives.
if(EDGECARVE_WITH_ARAVIS AND EDGECARVE_WITH_V4L2 AND EDGECARVE_WITH_NMEA_LOG AND
   EDGECARVE_WITH_CANDUMP_LOG)
  # Live sources end to end: GigE (Aravis fake camera, private network
  # namespace) and V4L2 (LD_PRELOAD shim) with CAN + NMEA logs of the same drive.
  edgecarve_add_test(NAME integration/live_sources SRCS live_sources_test.cc live_drive_fixture.cc
    LINK edgecarve_integration_support edgecarve_mesh edgecarve_replay edgecarve_can edgecarve_gnss
         edgecarve_state
         PkgConfig::ARAVIS opencv_core opencv_imgcodecs nlohmann_json::nlohmann_json
    LABELS integration gige TIMEOUT 600)
  target_compile_definitions(test_integration_live_sources PRIVATE
    EDGECARVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    FAKE_V4L2_SHIM_PATH="$<TARGET_FILE:fake_v4l2_shim>")
  add_dependencies(test_integration_live_sources edgecarved edgecarvectl edgecarve-sim fake_v4l2_shim)
endif()

# Plain replay of the KITTI sample end to end (skips without it).
edgecarve_add_test(NAME integration/kitti_accuracy SRCS kitti_accuracy_test.cc
  LINK edgecarve_test_support edgecarve_mesh nlohmann_json::nlohmann_json LABELS integration TIMEOUT 300)
target_compile_definitions(test_integration_kitti_accuracy PRIVATE
  EDGECARVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_integration_kitti_accuracy edgecarved edgecarve-eval)

# A generated drive with traffic through front-end, back-end (moving-point
# removal off and on) and the mover figures, in process (docs/MOVING_OBJECTS.md).
edgecarve_add_test(NAME integration/traffic SRCS traffic_test.cc
  LINK edgecarve_test_support edgecarve_frontend edgecarve_carving edgecarve_sim edgecarve_eval
       edgecarve_replay edgecarve_mesh
  LABELS integration TIMEOUT 300)

# edgecarve-foxglove against Foxglove's official client (node + npm packages
# in <build>/foxglove-node; skips with the install command when absent, fails
# instead under EDGECARVE_REQUIRE_FOXGLOVE_CLIENT, which CI sets).
if(TARGET edgecarve-foxglove)
  edgecarve_add_test(NAME integration/foxglove SRCS foxglove_test.cc
    LINK edgecarve_integration_support edgecarve_mesh nlohmann_json::nlohmann_json
    LABELS integration TIMEOUT 300)
  target_compile_definitions(test_integration_foxglove PRIVATE
    EDGECARVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    EDGECARVE_FOXGLOVE_NODE_DIR="${PROJECT_BINARY_DIR}/foxglove-node")
  add_dependencies(test_integration_foxglove edgecarved edgecarvectl edgecarve-sim edgecarve-foxglove)
endif()

# A stop and a --resume start where the vehicle stood: the map goes on from
# the live surface (docs/DAEMON.md, "Resume rules").
edgecarve_add_test(NAME integration/restart SRCS restart_test.cc
  LINK edgecarve_integration_support edgecarve_mesh edgecarve_state edgecarve_replay edgecarve_eval
       CGAL::CGAL
  LABELS integration TIMEOUT 600)
add_dependencies(test_integration_restart edgecarved edgecarvectl edgecarve-sim)
