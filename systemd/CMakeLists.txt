# systemd units: one copy for installation (ExecStart at the installed
# binary) and one in the build tree (ExecStart at the built binary) that the
# tests verify with systemd-analyze.
set(EDGECARVED_PATH "${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_SBINDIR}/edgecarved")
set(EDGECARVE_CONFIG_PATH "/etc/edgecarve/edgecarved.yaml")
configure_file(edgecarved.service.in "${CMAKE_CURRENT_BINARY_DIR}/install/edgecarved.service" @ONLY)
set(EDGECARVED_PATH "${PROJECT_BINARY_DIR}/bin/edgecarved")
configure_file(edgecarved.service.in "${CMAKE_CURRENT_BINARY_DIR}/build/edgecarved.service" @ONLY)
configure_file(edgecarved.socket "${CMAKE_CURRENT_BINARY_DIR}/build/edgecarved.socket" COPYONLY)

# Relative to the prefix by default; the Debian package passes the absolute
# /lib/systemd/system of Debian 12 (debian/rules).
set(EDGECARVE_SYSTEMD_UNIT_DIR "lib/systemd/system" CACHE STRING
    "Where the systemd units are installed (relative to the prefix, or absolute)")
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/install/edgecarved.service" edgecarved.socket
        DESTINATION "${EDGECARVE_SYSTEMD_UNIT_DIR}" COMPONENT daemon)
install(FILES edgecarve-clients.conf DESTINATION lib/sysusers.d RENAME edgecarve.conf
        COMPONENT daemon)
# The default configuration lives in /etc whatever the prefix (DESTDIR applies).
install(FILES "${PROJECT_SOURCE_DIR}/config/edgecarved.yaml" DESTINATION /etc/edgecarve
        COMPONENT daemon)
