// edgecarvectl: queries a running edgecarved (flags modelled on gpspipe).
#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "core/common/error.h"
#include "tools/ctl/changes_reply.h"
#include "tools/ctl/ctl_text.h"
#include "tools/ctl/export_command.h"
#include "tools/ctl/query_client.h"

namespace {

int Usage(const std::string& problem) {
  std::fprintf(stderr, "edgecarvectl: %s\n\n%s", problem.c_str(),
               edgecarve::ctl::OverviewText().c_str());
  return 2;
}

// The reply line, or an exception; ERROR replies print and exit 1.
nlohmann::json Reply(edgecarve::QueryClient& client, edgecarve::DurationNs timeout_ns,
                     std::string* raw) {
  const std::optional<std::string> line = client.ReadLine(timeout_ns);
  if (!line) throw edgecarve::InputError("edgecarvectl", "timed out waiting for a reply");
  *raw = *line;
  nlohmann::json reply = nlohmann::json::parse(*line, nullptr, false);
  if (reply.is_discarded() || !reply.is_object()) {
    throw edgecarve::InputError("edgecarvectl", "malformed reply: " + line->substr(0, 200));
  }
  return reply;
}

}  // namespace

int main(int argc, char** argv) {
  // export reads a state directory, not the socket: its own options.
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "export") return edgecarve::RunExportCommand(argc, argv);
  }
  std::string socket_path = "/run/edgecarve.sock";
  if (const char* env = std::getenv("EDGECARVE_SOCKET"); env != nullptr && *env != '\0') {
    socket_path = env;
  }
  std::string command, output, center, radius, since = "0";
  long count = -1;
  double seconds = -1.0;
  bool json_output = false, help = false;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&](std::string* out) {
      if (i + 1 >= argc) return false;
      *out = argv[++i];
      return true;
    };
    std::string v;
    if (arg == "-h" || arg == "--help") {
      help = true;  // printed after the loop: "COMMAND --help" is that command's help
    } else if (arg == "--json") {
      json_output = true;
    } else if (command == "help" && arg[0] != '-') {
      command = arg;
      help = true;
    } else if (arg == "--socket") {
      if (!value(&socket_path)) return Usage("--socket needs a path");
    } else if (arg == "-o") {
      if (!value(&output)) return Usage("-o needs a file");
    } else if (arg == "--center") {
      if (!value(&center)) return Usage("--center needs X,Y,Z");
    } else if (arg == "--radius") {
      if (!value(&radius)) return Usage("--radius needs metres");
    } else if (arg == "--since") {
      if (!value(&since)) return Usage("--since needs a map version");
    } else if (arg == "-n") {
      if (!value(&v)) return Usage("-n needs a count");
      char* end = nullptr;
      count = std::strtol(v.c_str(), &end, 10);
      if (*end != '\0' || count < 1) return Usage("-n needs a positive count");
    } else if (arg == "-x") {
      if (!value(&v)) return Usage("-x needs seconds");
      char* end = nullptr;
      seconds = std::strtod(v.c_str(), &end);
      if (*end != '\0' || !(seconds > 0)) return Usage("-x needs a positive number of seconds");
    } else if (command.empty() && arg[0] != '-') {
      command = arg;
    } else {
      return Usage("unexpected argument '" + arg + "'");
    }
  }
  if (help || command == "help") {
    const edgecarve::ctl::CommandHelp* c = edgecarve::ctl::FindCommand(command);
    std::fputs(c != nullptr ? edgecarve::ctl::CommandText(*c).c_str()
                            : edgecarve::ctl::OverviewText().c_str(),
               stdout);
    return 0;
  }
  if (command.empty()) return Usage("no command");
  const edgecarve::DurationNs timeout_ns =
      edgecarve::SecondsToNanos(seconds > 0 && command != "watch" ? seconds : 30.0);
  try {
    edgecarve::QueryClient client;
    client.Connect(socket_path, timeout_ns);
    std::string raw;
    if (command == "status" || command == "stats" || command == "snapshot") {
      client.Send(command == "status" ? "?STATUS;" : command == "stats" ? "?STATS;" : "?SNAPSHOT;");
      const nlohmann::json reply = Reply(client, timeout_ns, &raw);
      const std::string kind = reply.value("class", "");
      if (json_output || kind == "ERROR") {
        std::printf("%s\n", raw.c_str());
      } else if (kind == "STATUS") {
        std::fputs(edgecarve::ctl::StatusText(reply).c_str(), stdout);
      } else if (kind == "STATS") {
        std::fputs(edgecarve::ctl::StatsText(reply).c_str(), stdout);
      } else {
        std::printf("%s\n", reply.value("queued", false) ? "snapshot requested" : raw.c_str());
      }
      return kind == "ERROR" ? 1 : 0;
    }
    if (command == "mesh") {
      if (output.empty()) return Usage("mesh needs -o FILE");
      std::string request = "?MESH;";
      if (!center.empty() || !radius.empty()) {
        double x = 0, y = 0, z = 0;
        char tail = 0;
        if (std::sscanf(center.c_str(), "%lf,%lf,%lf%c", &x, &y, &z, &tail) != 3) {
          return Usage("--center needs X,Y,Z");
        }
        char* end = nullptr;
        const double r = std::strtod(radius.c_str(), &end);
        if (radius.empty() || *end != '\0') return Usage("--radius needs metres");
        request = "?MESH=" + nlohmann::json({{"center", {x, y, z}}, {"radius", r}}).dump() + ";";
      }
      client.Send(request);
      const nlohmann::json reply = Reply(client, timeout_ns, &raw);
      if (reply.value("class", "") != "MESH") {
        std::fprintf(stderr, "%s\n", raw.c_str());
        return 1;
      }
      const std::string bytes = client.ReadBytes(reply.at("bytes").get<std::size_t>(), timeout_ns);
      if (output == "-") {
        std::fwrite(bytes.data(), 1, bytes.size(), stdout);
      } else {
        std::ofstream out(output, std::ios::binary);
        out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
        out.close();
        if (!out) throw edgecarve::InputError(output, "cannot write the mesh");
      }
      if (json_output) {
        std::fprintf(stderr, "%s\n", raw.c_str());
      } else {
        std::fprintf(stderr, "mesh: %zu bytes of binary PLY (map version %s, %s frames%s) -> %s\n",
                     bytes.size(), reply.value("version", nlohmann::json()).dump().c_str(),
                     reply.value("frames", nlohmann::json()).dump().c_str(),
                     reply.value("cropped", false) ? ", cropped" : "",
                     output == "-" ? "standard output" : output.c_str());
      }
      return 0;
    }
    if (command == "changes") {
      char* end = nullptr;
      const unsigned long long version = std::strtoull(since.c_str(), &end, 10);
      if (since.empty() || *end != '\0' || since[0] == '-') {
        return Usage("--since needs a map version (an integer >= 0)");
      }
      const edgecarve::ChangesReply reply = edgecarve::FetchChanges(client, version, 0, timeout_ns);
      if (json_output) {
        std::printf("%s\n", reply.header.dump().c_str());
        return 0;
      }
      std::uint64_t triangles = 0;
      for (const auto& mesh : reply.frozen) {
        std::printf("frozen %s: %zu vertices, %zu triangles\n", mesh.id.c_str(),
                    mesh.vertices.size(), mesh.triangles.size());
        triangles += mesh.triangles.size();
      }
      if (reply.live) {
        std::printf("live: %zu vertices, %zu triangles\n", reply.live->vertices.size(),
                    reply.live->triangles.size());
      }
      if (reply.camera) {
        std::printf("camera at %.3f %.3f %.3f (time_ns %lld)\n", reply.camera->position[0],
                    reply.camera->position[1], reply.camera->position[2],
                    static_cast<long long>(reply.camera->time_ns));
      }
      std::printf("version %llu%s: %zu frozen chunk(s) (%llu triangles), live %s, %zu pose(s)\n",
                  static_cast<unsigned long long>(reply.version),
                  reply.complete ? "" : " (incomplete: ask again with --since it)",
                  reply.frozen.size(), static_cast<unsigned long long>(triangles),
                  reply.live ? "changed" : "unchanged", reply.poses.size());
      return 0;
    }
    if (command == "watch") {
      client.Send("?WATCH={\"enable\":true};");
      const edgecarve::TimestampNs end =
          seconds > 0 ? edgecarve::MonotonicNowNs() + edgecarve::SecondsToNanos(seconds) : 0;
      long events = 0;
      while (count < 0 || events < count) {
        const edgecarve::DurationNs left =
            end == 0 ? edgecarve::kNanosPerSecond : end - edgecarve::MonotonicNowNs();
        if (end != 0 && left <= 0) break;
        const std::optional<std::string> line = client.ReadLine(left);
        if (!line) continue;
        const nlohmann::json event = nlohmann::json::parse(*line, nullptr, false);
        if (json_output || event.is_discarded()) {
          std::printf("%s\n", line->c_str());
        } else {
          std::fputs(edgecarve::ctl::EventText(event).c_str(), stdout);
        }
        std::fflush(stdout);
        if (!event.is_discarded() && event.value("class", "") == "SNAPSHOT") ++events;
      }
      return 0;
    }
    return Usage("unknown command '" + command + "'");
  } catch (const edgecarve::InputError& e) {
    std::fprintf(stderr, "edgecarvectl: %s\n", e.what());
    return 1;
  }
}
