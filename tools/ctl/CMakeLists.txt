add_library(edgecarve_query_client STATIC query_client.cc changes_reply.cc)
target_include_directories(edgecarve_query_client PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(edgecarve_query_client PUBLIC edgecarve_common nlohmann_json::nlohmann_json)
edgecarve_target_defaults(edgecarve_query_client)

edgecarve_add_executable(NAME edgecarvectl SRCS main.cc ctl_text.cc export_command.cc
  LINK edgecarve_query_client edgecarve_state nlohmann_json::nlohmann_json)
install(TARGETS edgecarvectl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT daemon)
install(FILES edgecarvectl.bash DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions
        RENAME edgecarvectl COMPONENT daemon)
