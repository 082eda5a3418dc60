# Documentation as shipped: manual pages, README commands.
if(EDGECARVE_MAN_ENABLED)
  edgecarve_add_test(NAME docs/man_pages SRCS man_pages_test.cc LINK edgecarve_daemon)
  target_compile_definitions(test_docs_man_pages PRIVATE
    EDGECARVE_TEST_BINARY_DIR="${PROJECT_BINARY_DIR}" EDGECARVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_docs_man_pages man_pages edgecarved edgecarvectl)
endif()
# Runs README.md's marked shell blocks against this build tree (about 30 s).
edgecarve_add_test(NAME docs/readme SRCS readme_test.cc TIMEOUT 600)
target_compile_definitions(test_docs_readme PRIVATE
  EDGECARVE_TEST_BINARY_DIR="${PROJECT_BINARY_DIR}" EDGECARVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_docs_readme edgecarved edgecarvectl edgecarve-sim)
if(TARGET edgecarve-foxglove)  # README, "Watch a replay in Foxglove"
  add_dependencies(test_docs_readme edgecarve-foxglove)
endif()
# debian/ against the build: changelog version, .install lists (a staged install).
edgecarve_add_test(NAME docs/packaging SRCS packaging_test.cc)
target_compile_definitions(test_docs_packaging PRIVATE EDGECARVE_PROJECT_VERSION="${PROJECT_VERSION}"
  EDGECARVE_TEST_BINARY_DIR="${PROJECT_BINARY_DIR}" EDGECARVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_docs_packaging edgecarved edgecarvectl edgecarve-sim edgecarve-eval)
if(EDGECARVE_MAN_ENABLED)
  target_compile_definitions(test_docs_packaging PRIVATE EDGECARVE_MAN_ENABLED)
  add_dependencies(test_docs_packaging man_pages tool_man_pages)
endif()
