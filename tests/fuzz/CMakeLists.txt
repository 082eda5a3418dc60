# Fuzzing: libFuzzer executables (EDGECARVE_FUZZ_ENABLED, clang only) and a
# regression test replaying every seed and crash input (normal test suite).
# The bodies live in *_fuzz.cc so both run the same code.

set(EDGECARVE_FUZZ_BODY_SRCS
  ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_support.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/replay_fuzz.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/mesh_fuzz.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/gnss_fuzz.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/can_fuzz.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/daemon_fuzz.cc)

if(EDGECARVE_FUZZ_ENABLED)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "EDGECARVE_FUZZ_ENABLED needs clang (libFuzzer): configure a separate "
                        "tree with -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14")
  endif()
  set(fuzzers)
  # edgecarve_add_fuzzer(<name> <Body> <body source> <libraries>...) builds
  # <build>/fuzz/fuzz_<name>.
  function(edgecarve_add_fuzzer name body body_src)
    add_executable(fuzz_${name} fuzz_main.cc fuzz_support.cc ${body_src})
    target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
    target_compile_definitions(fuzz_${name} PRIVATE EDGECARVE_FUZZ_BODY=${body})
    set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                                                  "${PROJECT_BINARY_DIR}/fuzz")
    edgecarve_target_defaults(fuzz_${name})
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  endfunction()
  edgecarve_add_fuzzer(oxts FuzzOxts replay_fuzz.cc edgecarve_replay)
  edgecarve_add_fuzzer(timestamps FuzzTimestamps replay_fuzz.cc edgecarve_replay)
  edgecarve_add_fuzzer(key_value FuzzKeyValue replay_fuzz.cc edgecarve_replay)
  edgecarve_add_fuzzer(ply FuzzPly mesh_fuzz.cc edgecarve_mesh)
  edgecarve_add_fuzzer(nmea FuzzNmea gnss_fuzz.cc edgecarve_gnss)
  edgecarve_add_fuzzer(gpsd FuzzGpsd gnss_fuzz.cc edgecarve_gnss)
  edgecarve_add_fuzzer(candump FuzzCandump can_fuzz.cc edgecarve_can)
  edgecarve_add_fuzzer(dbc FuzzDbc can_fuzz.cc edgecarve_can)
  edgecarve_add_fuzzer(can_decode FuzzCanDecode can_fuzz.cc edgecarve_can)
  edgecarve_add_fuzzer(config FuzzConfig daemon_fuzz.cc edgecarve_daemon)
  edgecarve_add_fuzzer(request FuzzRequest daemon_fuzz.cc edgecarve_daemon)
  add_custom_target(edgecarve_fuzzers DEPENDS fuzz_oxts fuzz_timestamps fuzz_key_value fuzz_ply
    fuzz_nmea fuzz_gpsd fuzz_candump fuzz_dbc fuzz_can_decode fuzz_config fuzz_request)
endif()

if(EDGECARVE_TESTS_ENABLED)
  edgecarve_add_test(NAME fuzz/regressions SRCS regression_test.cc ${EDGECARVE_FUZZ_BODY_SRCS}
    LINK edgecarve_replay edgecarve_mesh edgecarve_gnss edgecarve_can edgecarve_daemon TIMEOUT 120)
  target_compile_definitions(test_fuzz_regressions PRIVATE
    EDGECARVE_FUZZ_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
endif()
