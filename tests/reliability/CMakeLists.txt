# Fault injection, socket abuse and security checks against the real
# edgecarved (docs/RELIABILITY.md). They run the daemon built in this tree.
set(reliability_links edgecarve_integration_support edgecarve_mesh nlohmann_json::nlohmann_json)
edgecarve_add_test(NAME reliability/fault_injection SRCS fault_injection_test.cc
  LINK ${reliability_links} opencv_core opencv_imgcodecs LABELS "reliability;integration"
  TIMEOUT 1200)
edgecarve_add_test(NAME reliability/socket_abuse SRCS socket_abuse_test.cc
  LINK ${reliability_links} LABELS "reliability;integration;threads" TIMEOUT 600)
edgecarve_add_test(NAME reliability/security SRCS security_test.cc
  LINK ${reliability_links} LABELS "reliability;integration" TIMEOUT 900)
edgecarve_add_test(NAME reliability/durable_map SRCS durable_map_test.cc
  LINK ${reliability_links} edgecarve_state CGAL::CGAL LABELS "reliability;integration" TIMEOUT 900)
foreach(t fault_injection socket_abuse security durable_map)
  add_dependencies(test_reliability_${t} edgecarved edgecarvectl edgecarve-sim)
endforeach()

# Power-cut ordering test: a small writer of the state directory run under an
# LD_PRELOAD shim that cuts at each file-system operation in turn.
add_library(powercut_shim SHARED powercut_shim.c)
target_link_libraries(powercut_shim PRIVATE dl)
target_compile_options(powercut_shim PRIVATE -Wall -Wextra -Werror -O2)
set_target_properties(powercut_shim PROPERTIES C_STANDARD 11)
edgecarve_add_executable(NAME edgecarve-test-state-writer SRCS state_writer_main.cc
  LINK edgecarve_daemon)
edgecarve_add_test(NAME reliability/power_cut SRCS power_cut_test.cc
  LINK ${reliability_links} edgecarve_state edgecarve_carving LABELS "reliability" TIMEOUT 600)
target_compile_definitions(test_reliability_power_cut PRIVATE
  POWERCUT_SHIM_PATH="$<TARGET_FILE:powercut_shim>"
  STATE_WRITER_PATH="$<TARGET_FILE:edgecarve-test-state-writer>")
add_dependencies(test_reliability_power_cut powercut_shim edgecarve-test-state-writer)
