# Benchmark programs (performance is measured here, never in timed tests).
edgecarve_add_executable(NAME edgecarve-frontend-bench SRCS frontend_bench.cc
  LINK edgecarve_frontend edgecarve_carving edgecarve_eval edgecarve_mesh edgecarve_replay edgecarve_common
       opencv_core)
edgecarve_add_executable(NAME edgecarve-carving-drive SRCS carving_drive.cc
  LINK edgecarve_carving edgecarve_synthetic_drive edgecarve_mesh)
if(EDGECARVE_BENCHMARKS_ENABLED)
  edgecarve_add_executable(NAME edgecarve-carving-bench SRCS carving_bench.cc
    LINK edgecarve_carving CGAL::CGAL benchmark::benchmark)
  edgecarve_add_executable(NAME edgecarve-frontend-kernels-bench SRCS frontend_kernels_bench.cc
    LINK edgecarve_frontend opencv_video opencv_imgproc opencv_core benchmark::benchmark)
endif()
# End-to-end pipeline benchmark: per-stage times, real-time factor, points, RSS.
edgecarve_add_executable(NAME edgecarve-benchmark SRCS pipeline_bench.cc
  LINK edgecarve_frontend edgecarve_carving edgecarve_mesh edgecarve_replay edgecarve_common
       nlohmann_json::nlohmann_json)
# Snapshot cost along a long synthetic drive (live part vs whole map).
edgecarve_add_executable(NAME edgecarve-snapshot-bench SRCS snapshot_bench.cc
  LINK edgecarve_daemon edgecarve_carving edgecarve_synthetic_drive)
