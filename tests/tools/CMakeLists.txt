# tests of tools/: one folder per program.
add_subdirectory(bench)
add_subdirectory(eval)
add_subdirectory(sim)
add_subdirectory(foxglove)
