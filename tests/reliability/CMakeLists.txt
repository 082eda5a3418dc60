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
foreach(t fault_injection socket_abuse security)
  add_dependencies(test_reliability_${t} edgecarved edgecarvectl edgecarve-sim)
endforeach()
