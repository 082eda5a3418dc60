# systemd units: one copy for installation (ExecStart at the installed
# binary) and one in the build tree (ExecStart at the built binary) that the
# tests verify with systemd-analyze.
set(EDGECARVED_PATH "${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_SBINDIR}/edgecarved")
set(EDGECARVE_CONFIG_PATH "/etc/edgecarve/edgecarved.yaml")
configure_file(edgecarved.service.in "${CMAKE_CURRENT_BINARY_DIR}/install/edgecarved.service" @ONLY)
set(EDGECARVED_PATH "${PROJECT_BINARY_DIR}/bin/edgecarved")
configure_file(edgecarved.service.in "${CMAKE_CURRENT_BINARY_DIR}/build/edgecarved.service" @ONLY)
configure_file(edgecarved.socket "${CMAKE_CURRENT_BINARY_DIR}/build/edgecarved.socket" COPYONLY)

install(FILES "${CMAKE_CURRENT_BINARY_DIR}/install/edgecarved.service" edgecarved.socket
        DESTINATION lib/systemd/system COMPONENT daemon)
install(FILES edgecarve-clients.conf DESTINATION lib/sysusers.d RENAME edgecarve.conf
        COMPONENT daemon)
# The default configuration lives in /etc whatever the prefix (DESTDIR applies).
install(FILES "${PROJECT_SOURCE_DIR}/config/edgecarved.yaml" DESTINATION /etc/edgecarve
        COMPONENT daemon)

# Debian package for the vehicle computer: configure with
# -DCMAKE_INSTALL_PREFIX=/usr, then `cpack -G DEB` in the build directory.
set(CPACK_GENERATOR "DEB")
# Only what the vehicle computer runs: the daemon, its client, units, config.
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL daemon)
set(CPACK_COMPONENTS_GROUPING ALL_COMPONENTS_IN_ONE)
set(CPACK_PACKAGE_NAME "edgecarve")
set(CPACK_PACKAGE_VENDOR "edgecarve")
set(CPACK_PACKAGE_CONTACT "edgecarve maintainers <edgecarve@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_VERSION "${PROJECT_VERSION}")
set(CPACK_PACKAGING_INSTALL_PREFIX "${CMAKE_INSTALL_PREFIX}")
set(CPACK_DEBIAN_PACKAGE_SECTION "misc")
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA "${CMAKE_CURRENT_SOURCE_DIR}/debian/conffiles")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_OUTPUT_FILE_PREFIX "${PROJECT_BINARY_DIR}/packages")
include(CPack)
