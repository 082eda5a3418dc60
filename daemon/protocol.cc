#include "daemon/protocol.h"

#include <cctype>

#include "core/common/error.h"

namespace edgecarve {

Request ParseRequest(std::string_view line) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  const std::string quoted = "'" + std::string(line.substr(0, 80)) + "'";
  if (line.size() < 3 || line.front() != '?' || line.back() != ';') {
    throw InputError("", "Unrecognized request " + quoted + " (expected ?NAME; or ?NAME={...};)");
  }
  const std::string_view body = line.substr(1, line.size() - 2);
  const std::size_t equals = body.find('=');
  const std::string_view name = body.substr(0, equals);
  if (name.empty()) throw InputError("", "Unrecognized request " + quoted);
  for (const char c : name) {
    if (!std::isupper(static_cast<unsigned char>(c))) {
      throw InputError("", "Unrecognized request " + quoted + " (names are upper case)");
    }
  }
  Request request;
  request.name = std::string(name);
  request.params = nlohmann::json::object();
  if (equals != std::string_view::npos) {
    const std::string_view text = body.substr(equals + 1);
    nlohmann::json params = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (params.is_discarded() || !params.is_object()) {
      throw InputError("", "Malformed JSON parameters in " + quoted + " (expected an object)");
    }
    request.params = std::move(params);
  }
  return request;
}

std::string JsonLine(const nlohmann::json& object) {
  // Replacement of invalid UTF-8 keeps a hostile string from aborting a reply.
  return object.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

std::string ErrorLine(const std::string& message) {
  return JsonLine({{"class", "ERROR"}, {"message", message}});
}

nlohmann::json VersionObject() {
  return {{"class", "VERSION"},
          {"release", EDGECARVE_VERSION},
          {"proto_major", kProtoMajor},
          {"proto_minor", kProtoMinor}};
}

}  // namespace edgecarve
