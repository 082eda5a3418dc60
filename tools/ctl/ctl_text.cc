#include "tools/ctl/ctl_text.h"

#include <cstdio>
#include <ctime>

namespace edgecarve::ctl {
namespace {

using nlohmann::json;

constexpr const char* kOptions =
    "Options (before or after the command):\n"
    "  --socket PATH   the daemon's socket; default $EDGECARVE_SOCKET, else /run/edgecarve.sock\n"
    "  --json          print the daemon's replies as JSON lines (for scripts)\n"
    "  -x SECONDS      give up after SECONDS (default 30); watch: stop after SECONDS\n"
    "  -h, --help      this help; COMMAND --help (or help COMMAND) for one command\n";

const std::vector<CommandHelp> kCommands = {
    {"status", "the daemon's state, source, frames, map and last snapshot",
     "edgecarvectl [--socket PATH] [--json] status",
     "Prints one screen: the state (starting, running, finished, stopping), the\n"
     "source and its pace, frames processed, the map's size, its world frame and\n"
     "origin, the last snapshot and, for live sources, each input's counters.\n"
     "--json prints the STATUS object instead (docs/DAEMON.md lists its fields).\n"
     "\n"
     "Example:\n"
     "  edgecarvectl status\n"
     "  edgecarvectl --json status | jq .mesh.triangles\n"},
    {"stats", "counters: frames, stage times, queues, map, server, budget",
     "edgecarvectl [--socket PATH] [--json] stats",
     "Prints every counter of the STATS object, one line per group (frames,\n"
     "stages in milliseconds, queues, map, server, budget, snapshots, watchdog).\n"
     "--json prints the object itself.\n"},
    {"mesh", "write the current map (or a part of it) as binary PLY",
     "edgecarvectl [--socket PATH] [--json] mesh -o FILE [--center X,Y,Z --radius R]",
     "Writes the live mesh as binary little-endian PLY to FILE ('-' = standard\n"
     "output) and a summary line to standard error (--json: the MESH header):\n"
     "the whole map, streamed whatever its size.\n"
     "  -o FILE           where to write it (required)\n"
     "  --center X,Y,Z    with --radius: only triangles within R metres of this\n"
     "  --radius R        point of the world frame (a part must fit the\n"
     "                    daemon's server.max_mesh_bytes)\n"
     "\n"
     "Example:\n"
     "  edgecarvectl mesh -o map.ply\n"
     "  edgecarvectl mesh --center 10,0,0 --radius 30 -o part.ply\n"},
    {"changes", "what changed in the map since a version (frozen chunks, live part, poses)",
     "edgecarvectl [--socket PATH] [--json] changes [--since VERSION]",
     "Asks ?CHANGES (docs/DAEMON.md, \"Query protocol\"): the frozen chunks added\n"
     "since map version VERSION (default 0: all of them), the live part if it\n"
     "changed, the newest camera pose and the trajectory poses since then. Prints\n"
     "one line per chunk and a summary with the version to pass next time;\n"
     "--json prints the CHANGES header (the meshes are not printed). Replies are\n"
     "bounded by the daemon's server.max_mesh_bytes; an incomplete one says so.\n"
     "\n"
     "Example:\n"
     "  edgecarvectl changes\n"
     "  edgecarvectl changes --since 42\n"},
    {"snapshot", "ask the daemon to write a snapshot now",
     "edgecarvectl [--socket PATH] [--json] snapshot",
     "Queues a snapshot (mesh-NNNNNN.ply in the state directory, latest.ply\n"
     "pointing at it); 'watch' shows when it is written.\n"},
    {"watch", "print each snapshot as it is written",
     "edgecarvectl [--socket PATH] [--json] watch [-n COUNT] [-x SECONDS]",
     "Prints one line per SNAPSHOT event (sequence, path, size, frames).\n"
     "  -n COUNT     exit after COUNT snapshots\n"
     "  -x SECONDS   exit after SECONDS\n"
     "--json prints the events as JSON lines.\n"},
    {"export", "write the state directory's whole map as binary PLY, offline",
     "edgecarvectl export -o FILE [--state-dir DIR] [--map N] [--run N]",
     "Reads the state directory (no daemon needed) and writes every run's frozen\n"
     "tiles and last live snapshot as one binary PLY in the map's frame\n"
     "(docs/DAEMON.md, \"State directory\"). 'edgecarvectl export --help' lists\n"
     "the options.\n"
     "\n"
     "Example:\n"
     "  edgecarvectl export --state-dir /var/lib/edgecarve -o map.ply\n"},
};

std::string Number(const json& value) {
  if (value.is_number_integer() || value.is_number_unsigned()) return value.dump();
  if (!value.is_number_float()) return value.is_string() ? value.get<std::string>() : value.dump();
  char text[64];
  std::snprintf(text, sizeof text, "%.3f", value.get<double>());
  std::string s = text;
  while (s.size() > 1 && s.back() == '0') s.pop_back();
  if (s.back() == '.') s.pop_back();
  return s;
}

std::string Get(const json& object, const char* key, const std::string& fallback = "?") {
  if (!object.is_object() || !object.contains(key)) return fallback;
  return Number(object.at(key));
}

// "2026-03-14 10:00:02.700 UTC" from Unix-epoch nanoseconds.
std::string UtcTime(std::int64_t ns) {
  const std::time_t seconds = static_cast<std::time_t>(ns / 1'000'000'000);
  std::tm tm{};
  gmtime_r(&seconds, &tm);
  char text[64];
  std::strftime(text, sizeof text, "%Y-%m-%d %H:%M:%S", &tm);
  char out[96];
  std::snprintf(out, sizeof out, "%s.%03d UTC", text, static_cast<int>((ns / 1'000'000) % 1000));
  return out;
}

std::string Line(const std::string& label, const std::string& text) {
  return label + std::string(label.size() < 10 ? 10 - label.size() : 1, ' ') + text + "\n";
}

std::string Duration(const json& seconds_value) {
  if (!seconds_value.is_number()) return "?";
  const double seconds = seconds_value.get<double>();
  char text[64];
  const long whole = static_cast<long>(seconds);
  if (seconds < 60) {
    std::snprintf(text, sizeof text, "%.1f s", seconds);
  } else if (seconds < 3600) {
    std::snprintf(text, sizeof text, "%ld min %02ld s", whole / 60, whole % 60);
  } else {
    std::snprintf(text, sizeof text, "%ld h %02ld min", whole / 3600, whole / 60 % 60);
  }
  return text;
}

// "a 1, b 2, c.d 3": the scalars of an object, nested objects flattened.
std::string Flat(const json& object, const std::string& prefix = "") {
  std::string out;
  for (auto it = object.begin(); it != object.end(); ++it) {
    std::string part;
    if (it->is_object()) {
      part = Flat(*it, prefix + it.key() + ".");
    } else if (it->is_array()) {
      part = prefix + it.key() + " [" + std::to_string(it->size()) + "]";
    } else {
      part = prefix + it.key() + " " + Number(*it);
    }
    if (!part.empty()) out += (out.empty() ? "" : ", ") + part;
  }
  return out;
}

}  // namespace

const std::vector<CommandHelp>& Commands() { return kCommands; }

const CommandHelp* FindCommand(const std::string& name) {
  for (const CommandHelp& c : kCommands) {
    if (name == c.name) return &c;
  }
  return nullptr;
}

std::string OverviewText() {
  std::string out = "Usage: edgecarvectl [OPTIONS] COMMAND [COMMAND OPTIONS]\n\n";
  out += "Queries a running edgecarved over its Unix socket (edgecarvectl(1)).\n\nCommands:\n";
  for (const CommandHelp& c : kCommands) {
    char line[160];
    std::snprintf(line, sizeof line, "  %-10s %s\n", c.name, c.summary);
    out += line;
  }
  out += "\n";
  out += kOptions;
  out += "\nExit status: 0 success, 1 daemon error or no connection, 2 usage.\n";
  return out;
}

std::string CommandText(const CommandHelp& c) {
  std::string summary = c.summary;
  if (!summary.empty() && summary[0] >= 'a' && summary[0] <= 'z') summary[0] -= 'a' - 'A';
  return std::string("Usage: ") + c.usage + "\n\n" + summary + ".\n\n" + c.details + "\n" +
         kOptions;
}

std::string StatusText(const json& s) {
  std::string out;
  out += "edgecarved " + Get(s, "release") + ": " + Get(s, "state") + ", up " +
         Duration(s.value("uptime_s", json())) + "\n";
  const std::string source = Get(s, "source", "");
  out += Line("source",
              source.empty() ? "live sensors" : source + " (replay, " + Get(s, "rate") + ")");
  std::string frames = Get(s, "frames_processed") + " processed";
  if (const std::string total = Get(s, "frames_total", "0"); total != "0") frames += " of " + total;
  if (s.contains("frames_rejected")) frames += ", " + Get(s, "frames_rejected") + " rejected";
  frames += ", degradation level " + Get(s, "degrade_level");
  out += Line("frames", frames);
  if (s.contains("sensor_time_ns") && s["sensor_time_ns"].is_number_integer() &&
      s["sensor_time_ns"].get<std::int64_t>() > 0) {
    out += Line("sensor", UtcTime(s["sensor_time_ns"].get<std::int64_t>()) + " (last frame)");
  }
  if (s.contains("mesh")) {
    const json& m = s["mesh"];
    out += Line("map", Get(m, "vertices") + " vertices, " + Get(m, "triangles") + " triangles, " +
                           Get(m, "retired_chunks") + " retired chunks (version " +
                           Get(m, "version") + ")");
  }
  std::string frame = Get(s, "frame", "");
  if (s.contains("origin") && s["origin"].is_array() && s["origin"].size() == 3) {
    char origin[128];
    std::snprintf(origin, sizeof origin, ", origin %.7f, %.7f, %.2f m",
                  s["origin"][0].get<double>(), s["origin"][1].get<double>(),
                  s["origin"][2].get<double>());
    frame += origin;
  }
  if (!frame.empty()) out += Line("frame", frame);
  if (s.contains("snapshot")) {
    const json& snap = s["snapshot"];
    out += Line("snapshot", "#" + Get(snap, "sequence") + " " + Get(snap, "path") + " (" +
                                Get(snap, "triangles") + " triangles)");
  } else {
    out += Line("snapshot", "none yet");
  }
  if (s.contains("inputs") && s["inputs"].is_object()) {
    for (auto it = s["inputs"].begin(); it != s["inputs"].end(); ++it) {
      out += Line("input " + it.key(), it->is_object() ? Flat(*it) : Number(*it));
    }
  }
  return out;
}

std::string StatsText(const json& stats) {
  std::string out;
  for (auto it = stats.begin(); it != stats.end(); ++it) {
    if (it.key() == "class") continue;
    if (it->is_object()) {
      // Groups of groups (stages, queues) get one line per member.
      bool nested = false;
      for (const auto& member : *it) nested = nested || member.is_object() || member.is_array();
      if (!nested) {
        out += Line(it.key(), Flat(*it));
        continue;
      }
      for (auto m = it->begin(); m != it->end(); ++m) {
        const std::string label = it.key() + "." + m.key();
        if (m->is_array()) {
          for (const auto& item : *m) {
            out += label + ": " + (item.is_object() ? Flat(item) : Number(item)) + "\n";
          }
        } else {
          out += label + ": " + (m->is_object() ? Flat(*m) : Number(*m)) + "\n";
        }
      }
    } else if (it->is_array()) {
      for (const auto& item : *it) {
        out += it.key() + ": " + (item.is_object() ? Flat(item) : Number(item)) + "\n";
      }
    } else {
      out += Line(it.key(), Number(*it));
    }
  }
  return out;
}

std::string EventText(const json& e) {
  const std::string kind = e.value("class", "");
  if (kind == "WATCH") return "";
  if (kind == "SNAPSHOT") {
    return "snapshot #" + Get(e, "sequence") + " " + Get(e, "path") + ": " + Get(e, "vertices") +
           " vertices, " + Get(e, "triangles") + " triangles, " + Get(e, "frames") + " frames, " +
           Get(e, "bytes") + " bytes in " + Get(e, "duration_ms") + " ms\n";
  }
  return e.dump() + "\n";
}

}  // namespace edgecarve::ctl
