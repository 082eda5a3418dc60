add_library(edgecarve_test_support STATIC common/test_support.cc common/test_main.cc)
target_include_directories(edgecarve_test_support PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(edgecarve_test_support PUBLIC GTest::gtest GTest::gmock)
target_compile_definitions(edgecarve_test_support PRIVATE
  EDGECARVE_DEFAULT_DATA_DIR="${EDGECARVE_DEFAULT_DATA_DIR}"
  EDGECARVE_BINARY_DIR="${PROJECT_BINARY_DIR}")
edgecarve_target_defaults(edgecarve_test_support)

add_subdirectory(support)
add_subdirectory(core)
add_subdirectory(drivers)
add_subdirectory(daemon)
add_subdirectory(tools)
add_subdirectory(docs)
add_subdirectory(integration)
add_subdirectory(reliability)
add_subdirectory(fuzz)
