# edgecarve-foxglove: the map of a running edgecarved in Foxglove
# (docs/FOXGLOVE.md). Needs protobuf (libprotobuf-dev, protobuf-compiler)
# and websocketpp (libwebsocketpp-dev, on Boost.Asio); without them it is
# not built and its tests are not registered (they test `if(TARGET
# edgecarve-foxglove)`).
find_package(Protobuf)
find_path(WEBSOCKETPP_INCLUDE_DIR websocketpp/server.hpp)
find_package(Boost COMPONENTS system)
if(NOT Protobuf_FOUND OR NOT Protobuf_PROTOC_EXECUTABLE OR NOT WEBSOCKETPP_INCLUDE_DIR
   OR NOT Boost_FOUND)
  message(STATUS "edgecarve-foxglove not built: needs libprotobuf-dev, protobuf-compiler, "
                 "libwebsocketpp-dev and libboost-system-dev")
  return()
endif()

# Generated into the build tree; included as "foxglove/schemas.pb.h" (the
# schema file is registered as foxglove/schemas.proto).
set(_proto_out "${PROJECT_BINARY_DIR}/generated")
add_library(edgecarve_foxglove_schemas STATIC)
protobuf_generate(TARGET edgecarve_foxglove_schemas LANGUAGE cpp
  PROTOS "${CMAKE_CURRENT_SOURCE_DIR}/foxglove/schemas.proto"
  IMPORT_DIRS "${CMAKE_CURRENT_SOURCE_DIR}"
  PROTOC_OUT_DIR "${_proto_out}")
target_include_directories(edgecarve_foxglove_schemas PUBLIC "${_proto_out}")
target_link_libraries(edgecarve_foxglove_schemas PUBLIC protobuf::libprotobuf)

edgecarve_add_library(NAME edgecarve_foxglove
  SRCS bridge_options.cc scene_encoding.cc ws_protocol.cc bridge.cc
  PUBLIC_LINK edgecarve_query_client edgecarve_common edgecarve_foxglove_schemas Boost::system
              nlohmann_json::nlohmann_json Threads::Threads)
target_include_directories(edgecarve_foxglove SYSTEM PUBLIC "${WEBSOCKETPP_INCLUDE_DIR}")
# websocketpp 0.8.2 (Debian 12) declares constructors as template-ids, which
# C++20 rejects; the one file that includes its server is compiled as C++17
# (its interface, bridge.h, uses nothing newer).
# Under ThreadSanitizer GCC warns that Boost.Asio's atomic_thread_fence is
# not modelled (-Wtsan); the bridge's own synchronisation is mutexes and
# atomics, which it models.
if(EDGECARVE_TSAN_ENABLED)
  set_source_files_properties(bridge.cc PROPERTIES COMPILE_OPTIONS "-std=c++17;-Wno-tsan")
else()
  set_source_files_properties(bridge.cc PROPERTIES COMPILE_OPTIONS "-std=c++17")
endif()

edgecarve_add_executable(NAME edgecarve-foxglove SRCS main.cc LINK edgecarve_foxglove)
