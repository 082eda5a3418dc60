# tools: command-line programs.
add_subdirectory(synthetic_drive)
add_subdirectory(bench)
add_subdirectory(eval)
add_subdirectory(sim)
add_subdirectory(ctl)
add_subdirectory(foxglove)
