#include "tools/foxglove/bridge_options.h"

#include <cstdlib>
#include <functional>
#include <map>

#include "core/common/options.h"

namespace edgecarve::foxglove {

void BridgeOptions::Check() const {
  if (address.empty()) throw BadOption("address", address, "must not be empty");
  if (port < 0 || port > 65535) throw BadOption("port", port, "must be in [0, 65535]");
  if (socket_path.empty()) throw BadOption("socket", socket_path, "must not be empty");
  if (!(Positive(poll_period_s) && poll_period_s <= 60)) {
    throw BadOption("poll_period_s", poll_period_s, "must be in (0, 60]");
  }
  if (!(Positive(reconnect_period_s) && reconnect_period_s <= 60)) {
    throw BadOption("reconnect_period_s", reconnect_period_s, "must be in (0, 60]");
  }
  if (!(NonNegative(image_rate_hz) && image_rate_hz <= 30)) {
    throw BadOption("image_rate_hz", image_rate_hz, "must be in [0, 30]");
  }
  if (!(Positive(status_period_s) && status_period_s <= 3600)) {
    throw BadOption("status_period_s", status_period_s, "must be in (0, 3600]");
  }
  if (!(NonNegative(report_period_s) && report_period_s <= 3600)) {
    throw BadOption("report_period_s", report_period_s, "must be in [0, 3600]");
  }
  if (changes_max_bytes < 4096) {
    throw BadOption("changes_max_bytes", changes_max_bytes, "must be >= 4096");
  }
  if (max_queue_bytes < changes_max_bytes) {
    throw BadOption("max_queue_bytes", max_queue_bytes,
                    "must be >= changes_max_bytes (changes_max_bytes is " +
                        std::to_string(changes_max_bytes) + ")");
  }
  if (socket_send_buffer < 0 || socket_send_buffer > (64 << 20)) {
    throw BadOption("socket_send_buffer", socket_send_buffer, "must be in [0, 64 MiB]");
  }
  if (!(Positive(stall_disconnect_s))) {
    throw BadOption("stall_disconnect_s", stall_disconnect_s, "must be > 0");
  }
  if (max_viewers < 1 || max_viewers > 1024) {
    throw BadOption("max_viewers", max_viewers, "must be in [1, 1024]");
  }
  if (max_trajectory_poses < 2 || max_trajectory_poses > 100000) {
    throw BadOption("max_trajectory_poses", max_trajectory_poses, "must be in [2, 100000]");
  }
  if (max_client_message_bytes < 1024) {
    throw BadOption("max_client_message_bytes", max_client_message_bytes, "must be >= 1024");
  }
  if (!Finite(height_min_m)) throw BadOption("height_min_m", height_min_m, "must be finite");
  if (!(Finite(height_max_m) && height_max_m > height_min_m)) {
    throw BadOption("height_max_m", height_max_m,
                    "must be finite and > height_min_m (height_min_m is " +
                        OptionValueText(height_min_m) + ")");
  }
}

std::string BridgeUsage() {
  return "Usage: edgecarve-foxglove [options]\n"
         "\n"
         "Serves the map of a running edgecarved to Foxglove (WebSocket protocol\n"
         "foxglove.websocket.v1): in Foxglove, Open connection -> Foxglove WebSocket ->\n"
         "ws://127.0.0.1:8765. Channels: /edgecarve/mesh (foxglove.SceneUpdate),\n"
         "/tf (foxglove.FrameTransform world -> camera), /edgecarve/trajectory\n"
         "(foxglove.PosesInFrame), /edgecarve/image (foxglove.CompressedImage, JPEG\n"
         "with the edge-points), /edgecarve/status and /edgecarve/stats (JSON),\n"
         "/edgecarve/log (foxglove.Log). docs/FOXGLOVE.md describes them.\n"
         "\n"
         "  --socket PATH          the daemon's socket [$EDGECARVE_SOCKET, else "
         "/run/edgecarve.sock]\n"
         "  --address ADDR         address to listen on [127.0.0.1]\n"
         "  --port N               TCP port, 0 = any free one (printed) [8765]\n"
         "  --poll-period S        seconds between change requests to the daemon [0.2]\n"
         "  --image-rate HZ        camera images per second, 0 = none [2]\n"
         "  --status-period S      seconds between STATUS/STATS messages [1]\n"
         "  --report-period S      log the traffic counters every S seconds, 0 = never [0]\n"
         "  --color height|normal  mesh colour: by height or by face normal [height]\n"
         "  --height-range MIN,MAX heights (m) of the ends of the colour scale [-3,12]\n"
         "  --max-queue-bytes N    unsent bytes per viewer before messages are dropped [16777216]\n"
         "  --stall-disconnect S   disconnect a viewer whose queue has not drained for S seconds "
         "[10]\n"
         "  --socket-send-buffer N kernel send buffer per viewer, 0 = the kernel's autotuning [0]\n"
         "  --max-viewers N        connections served at once [64]\n"
         "  --max-trajectory N     poses in the trajectory message [500]\n"
         "  --changes-max-bytes N  payload bound of one request to the daemon [1048576]\n"
         "  -h, --help             this help\n";
}

std::string ParseBridgeArgs(const std::vector<std::string>& args, BridgeOptions* options,
                            bool* help) {
  *help = false;
  if (const char* env = std::getenv("EDGECARVE_SOCKET"); env != nullptr && *env != '\0') {
    options->socket_path = env;
  }
  auto number = [](const std::string& text, double* out) {
    char* end = nullptr;
    *out = std::strtod(text.c_str(), &end);
    return !text.empty() && *end == '\0';
  };
  auto integer = [](const std::string& text, long long* out) {
    char* end = nullptr;
    *out = std::strtoll(text.c_str(), &end, 10);
    return !text.empty() && *end == '\0';
  };
  for (std::size_t i = 1; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "-h" || arg == "--help") {
      *help = true;
      return "";
    }
    if (i + 1 >= args.size()) return arg + " needs a value (or it is unknown)";
    const std::string value = args[++i];
    double d = 0;
    long long n = 0;
    if (arg == "--socket") {
      options->socket_path = value;
    } else if (arg == "--address") {
      options->address = value;
    } else if (arg == "--port") {
      if (!integer(value, &n)) return "--port needs an integer, got '" + value + "'";
      options->port = static_cast<int>(n);
    } else if (arg == "--poll-period") {
      if (!number(value, &d)) return "--poll-period needs seconds, got '" + value + "'";
      options->poll_period_s = d;
    } else if (arg == "--image-rate") {
      if (!number(value, &d)) return "--image-rate needs Hz, got '" + value + "'";
      options->image_rate_hz = d;
    } else if (arg == "--status-period") {
      if (!number(value, &d)) return "--status-period needs seconds, got '" + value + "'";
      options->status_period_s = d;
    } else if (arg == "--report-period") {
      if (!number(value, &d)) return "--report-period needs seconds, got '" + value + "'";
      options->report_period_s = d;
    } else if (arg == "--color") {
      if (value == "height") {
        options->color = MeshColor::kHeight;
      } else if (value == "normal") {
        options->color = MeshColor::kNormal;
      } else {
        return "--color needs height or normal, got '" + value + "'";
      }
    } else if (arg == "--height-range") {
      const std::size_t comma = value.find(',');
      double lo = 0, hi = 0;
      if (comma == std::string::npos || !number(value.substr(0, comma), &lo) ||
          !number(value.substr(comma + 1), &hi)) {
        return "--height-range needs MIN,MAX in metres, got '" + value + "'";
      }
      options->height_min_m = lo;
      options->height_max_m = hi;
    } else if (arg == "--max-queue-bytes") {
      if (!integer(value, &n)) return "--max-queue-bytes needs bytes, got '" + value + "'";
      options->max_queue_bytes = n;
    } else if (arg == "--stall-disconnect") {
      if (!number(value, &d)) return "--stall-disconnect needs seconds, got '" + value + "'";
      options->stall_disconnect_s = d;
    } else if (arg == "--socket-send-buffer") {
      if (!integer(value, &n)) return "--socket-send-buffer needs bytes, got '" + value + "'";
      options->socket_send_buffer = static_cast<int>(n);
    } else if (arg == "--max-viewers") {
      if (!integer(value, &n)) return "--max-viewers needs a count, got '" + value + "'";
      options->max_viewers = static_cast<int>(n);
    } else if (arg == "--max-trajectory") {
      if (!integer(value, &n)) return "--max-trajectory needs a count, got '" + value + "'";
      options->max_trajectory_poses = static_cast<int>(n);
    } else if (arg == "--changes-max-bytes") {
      if (!integer(value, &n)) return "--changes-max-bytes needs bytes, got '" + value + "'";
      options->changes_max_bytes = n;
    } else {
      return "unknown option '" + arg + "'";
    }
  }
  return CheckMessage(*options);
}

}  // namespace edgecarve::foxglove
