edgecarve_add_library(NAME edgecarve_carving
  SRCS carver.cc carver_options.cc carver_votes.cc carver_manifold.cc carver_bridge.cc carver_body.cc carver_extract.cc
       carver_retire.cc carver_moving.cc carver_check.cc ray_walk.cc manifold_tests.cc map_export.cc
  PUBLIC_LINK edgecarve_common edgecarve_mesh Eigen3::Eigen
  PRIVATE_LINK CGAL::CGAL)
