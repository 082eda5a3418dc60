# drivers: sources of frames and poses, one folder per backend.
add_subdirectory(interface)
add_subdirectory(replay)
add_subdirectory(pixel)
add_subdirectory(v4l2)
add_subdirectory(aravis)
add_subdirectory(can)
add_subdirectory(gnss)
add_subdirectory(fusion)
