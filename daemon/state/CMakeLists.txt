# The state directory's on-disk format: atomic durable writes, the journal,
# tiled frozen surface and the offline export (used by edgecarved and
# edgecarvectl export, which needs no running daemon).
edgecarve_add_library(NAME edgecarve_state
  SRCS atomic_file.cc journal.cc map_state.cc
  PUBLIC_LINK edgecarve_common edgecarve_mesh nlohmann_json::nlohmann_json)
