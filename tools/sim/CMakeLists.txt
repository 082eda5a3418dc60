# edgecarve-sim: synthetic urban drives in the KITTI raw layout.
edgecarve_add_library(NAME edgecarve_sim
  SRCS sim_options.cc rig.cc path.cc scene.cc materials.cc objects.cc tile_generator.cc
    renderer.cc lidar.cc trajectory.cc gt_mesh_writer.cc kitti_writer.cc traffic.cc simulator.cc
  PUBLIC_LINK edgecarve_common edgecarve_mesh Eigen3::Eigen
  PRIVATE_LINK ${GeographicLib_LIBRARIES} opencv_imgcodecs opencv_core)
target_include_directories(edgecarve_sim SYSTEM PRIVATE ${GeographicLib_INCLUDE_DIRS})

edgecarve_add_executable(NAME edgecarve-sim SRCS main.cc LINK edgecarve_sim INSTALL)

if(EDGECARVE_BENCHMARKS_ENABLED)
  edgecarve_add_executable(NAME sim_bench SRCS sim_bench.cc LINK edgecarve_sim benchmark::benchmark)
endif()
