# Procedural back-end input (a street drive without images) for the carving
# tests and the benchmark programs; not part of the daemon.
edgecarve_add_library(NAME edgecarve_synthetic_drive
  SRCS synthetic_drive.cc
  PUBLIC_LINK edgecarve_common Eigen3::Eigen)
