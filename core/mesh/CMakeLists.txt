edgecarve_add_library(NAME edgecarve_mesh
  SRCS ply.cc ply_header.cc ply_read.cc mesh_topology.cc
  PUBLIC_LINK edgecarve_common Eigen3::Eigen)
