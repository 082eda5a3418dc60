edgecarve_add_test(NAME core/carving SRCS ray_walk_test.cc manifold_tests_test.cc carver_test.cc
    carver_moving_test.cc carver_resume_test.cc
  LINK edgecarve_carving edgecarve_synthetic_drive edgecarve_mesh CGAL::CGAL)
edgecarve_add_test(NAME core/carving_random SRCS carver_random_test.cc
  LINK edgecarve_carving edgecarve_mesh)
