// Client side of ?CHANGES (daemon/changes.h): one request, its header and
// its payload split into meshes. Used by edgecarvectl and edgecarve-foxglove.
#pragma once

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/common/time.h"
#include "tools/ctl/query_client.h"

namespace edgecarve {

// A mesh as the reply carries it: float32 x y z per vertex, three uint32
// vertex indices per triangle.
struct ChangedMesh {
  std::string id;  // "r<run>-c<chunk>" for frozen chunks, "live" for the live part
  std::vector<std::array<float, 3>> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;
};

struct ReplyPose {
  TimestampNs time_ns = 0;
  std::array<double, 3> position{};       // world frame, metres
  std::array<double, 4> rotation_xyzw{};  // world_from_camera
};

struct ChangesReply {
  nlohmann::json header;  // the CHANGES object as sent
  std::uint64_t version = 0;
  bool complete = false;
  bool reset = false;
  std::vector<ChangedMesh> frozen;
  std::optional<ChangedMesh> live;  // only when it changed
  std::optional<ReplyPose> camera;
  std::vector<ReplyPose> poses;
};

// Splits a header and its payload; throws InputError on a malformed reply.
ChangesReply DecodeChanges(const nlohmann::json& header, const std::string& payload);

// Sends ?CHANGES={"since":since[,"max_bytes":max_bytes]}; and reads the reply.
// Throws InputError on an ERROR reply, a timeout or a malformed reply.
ChangesReply FetchChanges(QueryClient& client, std::uint64_t since, std::int64_t max_bytes,
                          DurationNs timeout_ns);

}  // namespace edgecarve
