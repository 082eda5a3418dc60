#include "tools/ctl/changes_reply.h"

#include <bit>
#include <cstring>

#include "core/common/error.h"

namespace edgecarve {
namespace {

static_assert(std::endian::native == std::endian::little, "CHANGES payloads are little endian");

constexpr const char* kWhere = "CHANGES reply";

std::uint64_t Count(const nlohmann::json& object, const char* key) {
  const auto it = object.find(key);
  if (it == object.end() || !it->is_number_unsigned()) {
    throw InputError(kWhere, std::string("missing or bad \"") + key + "\"");
  }
  return it->get<std::uint64_t>();
}

ChangedMesh Cut(const std::string& id, std::uint64_t vertices, std::uint64_t triangles,
                const std::string& payload, std::size_t* offset) {
  const std::uint64_t need = (vertices + triangles) * 12;
  if (payload.size() - *offset < need) throw InputError(kWhere, "payload shorter than announced");
  ChangedMesh mesh;
  mesh.id = id;
  mesh.vertices.resize(vertices);
  mesh.triangles.resize(triangles);
  std::memcpy(mesh.vertices.data(), payload.data() + *offset, vertices * 12);
  *offset += vertices * 12;
  std::memcpy(mesh.triangles.data(), payload.data() + *offset, triangles * 12);
  *offset += triangles * 12;
  for (const auto& t : mesh.triangles) {
    for (const std::uint32_t v : t) {
      if (v >= vertices) throw InputError(kWhere, "mesh " + id + ": vertex index out of range");
    }
  }
  return mesh;
}

ReplyPose PoseOf(const nlohmann::json& array) {
  if (!array.is_array() || array.size() != 8) throw InputError(kWhere, "bad pose");
  ReplyPose pose;
  pose.time_ns = array[0].get<TimestampNs>();
  for (int k = 0; k < 3; ++k) pose.position[k] = array[1 + k].get<double>();
  for (int k = 0; k < 4; ++k) pose.rotation_xyzw[k] = array[4 + k].get<double>();
  return pose;
}

}  // namespace

ChangesReply DecodeChanges(const nlohmann::json& header, const std::string& payload) {
  if (!header.is_object() || header.value("class", "") != "CHANGES") {
    throw InputError(kWhere, "not a CHANGES object");
  }
  try {
    ChangesReply reply;
    reply.header = header;
    reply.version = Count(header, "version");
    reply.complete = header.at("complete").get<bool>();
    reply.reset = header.value("reset", false);
    std::size_t offset = 0;
    for (const auto& entry : header.at("frozen")) {
      reply.frozen.push_back(Cut(entry.at("id").get<std::string>(), Count(entry, "vertices"),
                                 Count(entry, "triangles"), payload, &offset));
    }
    if (const auto live = header.find("live"); live != header.end()) {
      reply.live =
          Cut("live", Count(*live, "vertices"), Count(*live, "triangles"), payload, &offset);
    }
    if (offset != payload.size()) throw InputError(kWhere, "payload longer than announced");
    if (const auto camera = header.find("camera"); camera != header.end()) {
      ReplyPose pose;
      pose.time_ns = camera->at("time_ns").get<TimestampNs>();
      for (int k = 0; k < 3; ++k) pose.position[k] = camera->at("position")[k].get<double>();
      for (int k = 0; k < 4; ++k) {
        pose.rotation_xyzw[k] = camera->at("rotation_xyzw")[k].get<double>();
      }
      reply.camera = pose;
    }
    for (const auto& pose : header.at("poses")) reply.poses.push_back(PoseOf(pose));
    return reply;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(kWhere, e.what());
  }
}

ChangesReply FetchChanges(QueryClient& client, std::uint64_t since, std::int64_t max_bytes,
                          DurationNs timeout_ns) {
  nlohmann::json params = {{"since", since}};
  if (max_bytes > 0) params["max_bytes"] = max_bytes;
  client.Send("?CHANGES=" + params.dump() + ";");
  const std::optional<std::string> line = client.ReadLine(timeout_ns);
  if (!line) throw InputError(kWhere, "timed out waiting for the reply");
  const nlohmann::json header = nlohmann::json::parse(*line, nullptr, false);
  if (header.is_discarded() || !header.is_object()) {
    throw InputError(kWhere, "malformed reply: " + line->substr(0, 200));
  }
  if (header.value("class", "") == "ERROR") {
    throw InputError(kWhere, header.value("message", std::string("ERROR")));
  }
  const auto bytes = header.find("bytes");
  if (bytes == header.end() || !bytes->is_number_unsigned()) {
    throw InputError(kWhere, "no \"bytes\" in " + line->substr(0, 200));
  }
  return DecodeChanges(header, client.ReadBytes(bytes->get<std::size_t>(), timeout_ns));
}

}  // namespace edgecarve
