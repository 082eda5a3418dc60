edgecarve_add_test(NAME tools/eval
  SRCS distance_test.cc metrics_test.cc ground_truth_test.cc artifacts_test.cc free_space_test.cc
    movers_test.cc test_meshes.cc
  LINK edgecarve_eval)
edgecarve_add_test(NAME tools/eval_kitti
  SRCS eval_tool_kitti_test.cc test_meshes.cc
  LINK edgecarve_eval edgecarve_replay opencv_imgcodecs nlohmann_json::nlohmann_json)
add_dependencies(test_tools_eval_kitti edgecarve-eval)
edgecarve_add_test(NAME tools/eval_cloudcompare
  SRCS cloudcompare_crosscheck_test.cc test_meshes.cc
  LINK edgecarve_eval edgecarve_replay nlohmann_json::nlohmann_json)
add_dependencies(test_tools_eval_cloudcompare edgecarve-eval)
edgecarve_add_test(NAME tools/eval_sim
  SRCS eval_tool_sim_test.cc test_meshes.cc
  LINK edgecarve_eval edgecarve_replay nlohmann_json::nlohmann_json)
add_dependencies(test_tools_eval_sim edgecarve-eval)
if(TARGET edgecarve-sim)
  add_dependencies(test_tools_eval_sim edgecarve-sim)
endif()
