// The query protocol: newline-delimited JSON on a Unix stream socket,
// modelled on gpsd's. Every object carries "class".
//
// On connect the server sends a banner:
//   {"class":"VERSION","release":"0.1.0","proto_major":1,"proto_minor":1}
// Requests are one per line, "?NAME;" or "?NAME={json};":
//   ?VERSION;  ?STATUS;  ?STATS;  ?SNAPSHOT;  ?MESH;  ?MESH={"center":[x,y,z],"radius":r};
//   ?WATCH={"enable":true};  ?CHANGES={"since":V};  (daemon/changes.h)  ?IMAGE;
// A MESH reply is a JSON header line {"class":"MESH","bytes":N,...} followed
// by exactly N bytes of binary PLY. Malformed requests get
// {"class":"ERROR","message":...} and the connection stays usable.
// proto_major changes on incompatible changes, proto_minor on additions;
// clients ignore unknown fields.
#pragma once

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <string_view>

namespace edgecarve {

inline constexpr int kProtoMajor = 1;
inline constexpr int kProtoMinor = 1;  // 1: ?CHANGES, ?IMAGE

struct Request {
  std::string name;       // "STATUS", "MESH", ...
  nlohmann::json params;  // object, empty when the request had none
};

// Parses one request line (without its '\n'; a trailing '\r' is ignored).
// Throws InputError with a message suitable for an ERROR reply.
Request ParseRequest(std::string_view line);

// {"class":"ERROR","message":...} as one line with its '\n'.
std::string ErrorLine(const std::string& message);
// Any JSON object as one line with its '\n'.
std::string JsonLine(const nlohmann::json& object);
nlohmann::json VersionObject();

}  // namespace edgecarve
