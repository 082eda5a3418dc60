# core: algorithms and types. No device I/O, no thread policy, no config
# parsing; links neither drivers nor daemon.
add_subdirectory(common)
add_subdirectory(mesh)
add_subdirectory(frontend)
add_subdirectory(carving)
