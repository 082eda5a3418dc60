edgecarve_add_test(NAME tools/sim
  SRCS sim_scene_test.cc sim_traffic_test.cc
  LINK edgecarve_sim edgecarve_mesh)
edgecarve_add_test(NAME tools/sim_drive
  SRCS sim_drive_test.cc sim_determinism_test.cc
  LINK edgecarve_sim edgecarve_replay edgecarve_mesh)
edgecarve_add_test(NAME tools/sim_klt
  SRCS sim_klt_test.cc
  LINK edgecarve_sim opencv_imgproc opencv_video opencv_core)
edgecarve_add_test(NAME tools/sim_cli SRCS sim_cli_test.cc)
add_dependencies(test_tools_sim_cli edgecarve-sim)
