// The Foxglove WebSocket protocol (subprotocol foxglove.websocket.v1, as
// published by Foxglove in ws-protocol's docs/spec.md), server side: the
// JSON text messages it sends, the client requests it understands
// (subscribe, unsubscribe) and the binary message-data frame.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

namespace edgecarve::foxglove {

inline constexpr const char* kSubprotocol = "foxglove.websocket.v1";

struct Channel {
  std::uint32_t id = 0;
  std::string topic;
  std::string encoding;         // "protobuf" or "json"
  std::string schema_name;      // "foxglove.SceneUpdate", ...
  std::string schema;           // base64 FileDescriptorSet, or a JSON Schema text
  std::string schema_encoding;  // "protobuf" or "jsonschema"
};

std::string ServerInfoJson(const std::string& session_id);
std::string AdvertiseJson(const std::vector<Channel>& channels);
// level 0 info, 1 warning, 2 error.
std::string StatusJson(int level, const std::string& message);

struct Subscribe {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> subscriptions;  // (id, channel id)
};
struct Unsubscribe {
  std::vector<std::uint32_t> subscription_ids;
};
// An operation this server does not offer (publishing, parameters, ...):
// answered with a status message, not a close.
struct Unsupported {
  std::string op;
};
using ClientRequest = std::variant<Subscribe, Unsubscribe, Unsupported>;

// Parses a text message; throws InputError for anything that is not a
// well-formed protocol message (the connection is then closed).
ClientRequest ParseClientText(const std::string& text);

// Opcode 1: uint8 1, uint32 subscription id, uint64 receive time (ns), payload;
// little endian.
std::string MessageDataFrame(std::uint32_t subscription_id, std::uint64_t time_ns,
                             const std::string& payload);

}  // namespace edgecarve::foxglove
