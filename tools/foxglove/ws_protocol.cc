#include "tools/foxglove/ws_protocol.h"

#include <bit>
#include <cstring>

#include "core/common/error.h"

namespace edgecarve::foxglove {
namespace {

static_assert(std::endian::native == std::endian::little, "frames are little endian");

constexpr const char* kWhere = "foxglove client message";

std::uint32_t Id(const nlohmann::json& object, const char* key) {
  const auto it = object.find(key);
  if (it == object.end() || !it->is_number_unsigned() || it->get<std::uint64_t>() > 0xffffffffULL) {
    throw InputError(kWhere, std::string("\"") + key + "\" must be an integer in [0, 2^32)");
  }
  return static_cast<std::uint32_t>(it->get<std::uint64_t>());
}

std::string Dump(const nlohmann::json& object) {
  return object.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace

std::string ServerInfoJson(const std::string& session_id) {
  return Dump({{"op", "serverInfo"},
               {"name", "edgecarve-foxglove"},
               {"capabilities", nlohmann::json::array()},
               {"supportedEncodings", nlohmann::json::array()},
               {"metadata", {{"source", "edgecarved"}}},
               {"sessionId", session_id}});
}

std::string AdvertiseJson(const std::vector<Channel>& channels) {
  nlohmann::json list = nlohmann::json::array();
  for (const Channel& c : channels) {
    list.push_back({{"id", c.id},
                    {"topic", c.topic},
                    {"encoding", c.encoding},
                    {"schemaName", c.schema_name},
                    {"schema", c.schema},
                    {"schemaEncoding", c.schema_encoding}});
  }
  return Dump({{"op", "advertise"}, {"channels", list}});
}

std::string StatusJson(int level, const std::string& message) {
  return Dump({{"op", "status"}, {"level", level}, {"message", message}});
}

ClientRequest ParseClientText(const std::string& text) {
  const nlohmann::json message = nlohmann::json::parse(text, nullptr, false);
  if (message.is_discarded() || !message.is_object()) {
    throw InputError(kWhere, "not a JSON object");
  }
  const auto op = message.find("op");
  if (op == message.end() || !op->is_string()) throw InputError(kWhere, "no \"op\" string");
  const std::string name = op->get<std::string>();
  if (name == "subscribe") {
    const auto list = message.find("subscriptions");
    if (list == message.end() || !list->is_array()) {
      throw InputError(kWhere, "subscribe needs a \"subscriptions\" array");
    }
    Subscribe request;
    for (const auto& entry : *list) {
      if (!entry.is_object()) throw InputError(kWhere, "a subscription must be an object");
      request.subscriptions.emplace_back(Id(entry, "id"), Id(entry, "channelId"));
    }
    return request;
  }
  if (name == "unsubscribe") {
    const auto list = message.find("subscriptionIds");
    if (list == message.end() || !list->is_array()) {
      throw InputError(kWhere, "unsubscribe needs a \"subscriptionIds\" array");
    }
    Unsubscribe request;
    for (const auto& id : *list) {
      if (!id.is_number_unsigned() || id.get<std::uint64_t>() > 0xffffffffULL) {
        throw InputError(kWhere, "subscription ids must be integers in [0, 2^32)");
      }
      request.subscription_ids.push_back(static_cast<std::uint32_t>(id.get<std::uint64_t>()));
    }
    return request;
  }
  return Unsupported{name.substr(0, 64)};
}

std::string MessageDataFrame(std::uint32_t subscription_id, std::uint64_t time_ns,
                             const std::string& payload) {
  std::string frame(13 + payload.size(), '\0');
  frame[0] = 0x01;
  std::memcpy(frame.data() + 1, &subscription_id, 4);
  std::memcpy(frame.data() + 5, &time_ns, 8);
  std::memcpy(frame.data() + 13, payload.data(), payload.size());
  return frame;
}

}  // namespace edgecarve::foxglove
