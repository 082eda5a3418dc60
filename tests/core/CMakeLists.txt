add_subdirectory(common)
add_subdirectory(mesh)
add_subdirectory(frontend)
add_subdirectory(carving)
