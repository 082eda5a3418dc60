edgecarve_add_test(NAME tools/benchmark
  SRCS benchmark_smoke_test.cc
  LINK edgecarve_mesh edgecarve_replay nlohmann_json::nlohmann_json)
foreach(program edgecarve-benchmark edgecarve-eval edgecarve-sim)
  if(TARGET ${program})
    add_dependencies(test_tools_benchmark ${program})
  endif()
endforeach()
