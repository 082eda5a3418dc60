edgecarve_add_test(NAME core/frontend_geometry
  SRCS frontend_epipolar_test.cc frontend_triangulation_test.cc frontend_options_test.cc
       parallel_test.cc
  LINK edgecarve_frontend edgecarve_common)
edgecarve_add_test(NAME core/frontend_chains
  SRCS frontend_edge_chains_test.cc
  LINK edgecarve_frontend edgecarve_common opencv_core opencv_imgproc)
edgecarve_add_test(NAME core/frontend_synthetic
  SRCS frontend_synthetic_test.cc
  LINK edgecarve_frontend edgecarve_test_scenes edgecarve_common)
edgecarve_add_test(NAME core/frontend_kitti
  SRCS frontend_kitti_test.cc
  LINK edgecarve_frontend edgecarve_replay edgecarve_common)
# Needs the generator (tools/sim) and the evaluator's distance queries (tools/eval).
edgecarve_add_test(NAME core/frontend_sim_gt
  SRCS frontend_sim_gt_test.cc
  LINK edgecarve_frontend edgecarve_sim edgecarve_eval edgecarve_replay edgecarve_mesh
       edgecarve_common)
