edgecarve_add_test(NAME core/mesh SRCS ply_test.cc ply_malformed_test.cc mesh_topology_test.cc
  LINK edgecarve_mesh)
