# Manual pages: scdoc sources rendered at build time and installed with the
# daemon. edgecarved.yaml(5) gets its KEYS section from the built daemon
# (`edgecarved --print-config-reference`, daemon/config_reference.h), that is
# from the schema the parser itself walks, so it lists exactly what
# `edgecarved --check-config` accepts.
find_program(EDGECARVE_SCDOC scdoc)
if(NOT EDGECARVE_SCDOC)
  message(FATAL_ERROR "scdoc not found (apt-get install scdoc), or configure with "
                      "-DEDGECARVE_MAN_ENABLED=OFF")
endif()

set(pages)
foreach(page edgecarved.8 edgecarvectl.1)
  configure_file(${page}.scd ${CMAKE_CURRENT_BINARY_DIR}/${page}.scd @ONLY)
  add_custom_command(OUTPUT ${page}
    COMMAND ${EDGECARVE_SCDOC} < ${page}.scd > ${page}
    DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/${page}.scd
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
    COMMENT "Rendering ${page}")
  list(APPEND pages ${CMAKE_CURRENT_BINARY_DIR}/${page})
endforeach()

configure_file(edgecarved.yaml.5.scd.in ${CMAKE_CURRENT_BINARY_DIR}/edgecarved.yaml.5.scd.in @ONLY)
add_custom_command(OUTPUT edgecarved.yaml.5
  COMMAND ${CMAKE_COMMAND} -DDAEMON=$<TARGET_FILE:edgecarved> -DSCDOC=${EDGECARVE_SCDOC}
          -DTEMPLATE=${CMAKE_CURRENT_BINARY_DIR}/edgecarved.yaml.5.scd.in
          -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/edgecarved.yaml.5
          -P ${CMAKE_CURRENT_SOURCE_DIR}/render_config_page.cmake
  DEPENDS edgecarved ${CMAKE_CURRENT_BINARY_DIR}/edgecarved.yaml.5.scd.in
          ${CMAKE_CURRENT_SOURCE_DIR}/render_config_page.cmake
  COMMENT "Rendering edgecarved.yaml.5 from the configuration schema")
list(APPEND pages ${CMAKE_CURRENT_BINARY_DIR}/edgecarved.yaml.5)

add_custom_target(man_pages ALL DEPENDS ${pages})
foreach(page ${pages})
  string(REGEX MATCH "[0-9]$" section "${page}")
  install(FILES ${page} DESTINATION ${CMAKE_INSTALL_MANDIR}/man${section} COMPONENT daemon)
endforeach()

# The tools' pages are their --help, installed with the tools (edgecarve-tools).
set(tool_pages)
foreach(tool edgecarve-sim edgecarve-eval)
  if(tool STREQUAL "edgecarve-sim")
    set(summary "generate a synthetic street drive in the KITTI raw layout")
  else()
    set(summary "compare a mesh with the ground truth of a drive")
  endif()
  add_custom_command(OUTPUT ${tool}.1
    COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:${tool}> -DNAME=${tool}
            "-DSUMMARY=${summary}" -DVERSION=${PROJECT_VERSION} -DSCDOC=${EDGECARVE_SCDOC}
            -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/${tool}.1
            -P ${CMAKE_CURRENT_SOURCE_DIR}/render_help_page.cmake
    DEPENDS ${tool} ${CMAKE_CURRENT_SOURCE_DIR}/render_help_page.cmake
    COMMENT "Rendering ${tool}.1 from ${tool} --help")
  list(APPEND tool_pages ${CMAKE_CURRENT_BINARY_DIR}/${tool}.1)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/${tool}.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
endforeach()
add_custom_target(tool_man_pages ALL DEPENDS ${tool_pages})
