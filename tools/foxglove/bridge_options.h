// Options of edgecarve-foxglove (docs/FOXGLOVE.md): where it listens, which
// daemon it reads, how often, and the bounds that keep its memory fixed
// whatever the viewers do.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace edgecarve::foxglove {

enum class MeshColor { kHeight, kNormal };

struct BridgeOptions {
  std::string address = "127.0.0.1";  // IPv4/IPv6 literal or host name to bind
  int port = 8765;                    // TCP port of the WebSocket server (0 = any free one)
  std::string socket_path = "/run/edgecarve.sock";  // the daemon's query socket
  double poll_period_s = 0.2;                       // how often the daemon is asked for changes (s)
  double reconnect_period_s = 1.0;  // wait before connecting to the daemon again (s)
  double image_rate_hz = 2.0;       // camera images (JPEG) per second, 0 = none (Hz)
  double status_period_s = 1.0;     // STATUS / STATS messages (s)
  double report_period_s = 0.0;     // a log line of the traffic counters this often, 0 = never (s)
  // Payload bound of one ?CHANGES request: a viewer catching up on a large
  // map gets it in parts of about this size per poll (bytes).
  std::int64_t changes_max_bytes = 1 << 20;
  // Bytes a viewer may have queued unsent (besides the message being
  // written); a message that would exceed it is dropped and counted (mesh
  // parts are sent again from the viewer's last delivered version), except
  // into an empty queue (bytes).
  std::int64_t max_queue_bytes = 16 << 20;
  // SO_SNDBUF of viewer sockets; 0 keeps the kernel's autotuning (up to
  // net.ipv4.tcp_wmem's maximum, 4 MiB by default) (bytes).
  int socket_send_buffer = 0;
  // A viewer whose send queue has not been empty for this long is
  // disconnected (s).
  double stall_disconnect_s = 10.0;
  int max_viewers = 64;                           // more connections are refused
  int max_trajectory_poses = 500;                 // PosesInFrame length (older poses are thinned)
  std::int64_t max_client_message_bytes = 65536;  // larger client messages close it (bytes)
  MeshColor color = MeshColor::kHeight;
  double height_min_m = -3.0;  // colour scale of --color height: blue at this height (m)
  double height_max_m = 12.0;  // ... red at this one (m)

  void Check() const;
};

// Parses the command line (argv[0] is skipped). Returns "" and fills
// *options, or the message of the first error; *help is set for --help.
std::string ParseBridgeArgs(const std::vector<std::string>& args, BridgeOptions* options,
                            bool* help);
std::string BridgeUsage();

}  // namespace edgecarve::foxglove
