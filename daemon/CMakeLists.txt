# daemon: orchestration, configuration, server, systemd glue.
add_subdirectory(state)
edgecarve_add_library(NAME edgecarve_daemon
  SRCS options.cc config.cc wake_signal.cc frame_queue.cc pose_track.cc
       map_ply.cc map_storage.cc chunk_store.cc snapshot_writer.cc core_loop.cc source_threads.cc
       protocol.cc changes.cc picture_jpeg.cc server.cc notifier.cc pipeline.cc daemon.cc daemon_report.cc
       live_sources.cc config_reference.cc config_descriptions.cc budget.cc
       recorder.cc
  PUBLIC_LINK edgecarve_common edgecarve_mesh edgecarve_state edgecarve_frontend edgecarve_carving
              edgecarve_replay
              edgecarve_driver_interface edgecarve_backends
              edgecarve_gnss edgecarve_can edgecarve_fusion yaml-cpp nlohmann_json::nlohmann_json
              PkgConfig::SYSTEMD Threads::Threads
  PRIVATE_LINK opencv_core opencv_imgproc opencv_imgcodecs)
target_compile_definitions(edgecarve_daemon PUBLIC EDGECARVE_VERSION="${PROJECT_VERSION}")

edgecarve_add_executable(NAME edgecarved SRCS main.cc LINK edgecarve_daemon)
install(TARGETS edgecarved RUNTIME DESTINATION ${CMAKE_INSTALL_SBINDIR} COMPONENT daemon)

# Units, default configuration and the Debian package (systemd/ has no
# entry in the top-level list, so it is added from here).
add_subdirectory(${PROJECT_SOURCE_DIR}/systemd ${PROJECT_BINARY_DIR}/systemd)
