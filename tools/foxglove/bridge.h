// edgecarve-foxglove's server: a client of the daemon's query socket that
// serves the map to Foxglove viewers over the Foxglove WebSocket protocol
// (ws_protocol.h). docs/FOXGLOVE.md has the design and the figures.
//
// Threads and what each owns:
// - the WebSocket thread (Boost.Asio event loop of websocketpp) owns every
//   connection, its subscriptions and all sending; nothing else touches a
//   connection.
// - the daemon thread owns the QueryClient, the trajectory and the encoders:
//   every poll_period_s it asks ?CHANGES once per distinct mesh cursor
//   (viewers in step share one request), asks ?IMAGE at image_rate_hz while
//   someone subscribes to images, encodes the messages and posts them to the
//   WebSocket thread.
// - the mesh cursors of the subscribers are the only shared state, under
//   mutex_: `requested` (set by the daemon thread when it posts a part) and
//   `delivered` (set by the WebSocket thread when the part was queued). A
//   part is queued only if it continues what was delivered; when one is
//   dropped (the viewer's queue is over max_queue_bytes) requested falls back
//   to delivered, so the viewer is sent that part again later: every frozen
//   chunk reaches every viewer once, and memory stays bounded.
// The daemon is never affected by a viewer: the bridge reads it at its own
// pace over one connection, whatever the viewers do.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "core/common/stats_fields.h"
#include "tools/foxglove/bridge_options.h"

namespace edgecarve::foxglove {

#define EDGECARVE_BRIDGE_FIELDS(X)                                                    \
  X(std::uint64_t, viewers, kState, "open WebSocket connections")                     \
  X(std::uint64_t, viewers_total, kSum, "connections ever accepted")                  \
  X(std::uint64_t, refused, kSum, "connections refused: wrong subprotocol, too many") \
  X(std::uint64_t, protocol_errors, kSum, "malformed client messages (closed)")       \
  X(std::uint64_t, messages_sent, kSum, "messages queued to viewers")                 \
  X(std::uint64_t, bytes_sent, kSum, "WebSocket payload bytes queued")                \
  X(std::uint64_t, dropped_messages, kSum, "messages dropped over max_queue_bytes")   \
  X(std::uint64_t, stall_disconnects, kSum, "viewers disconnected for not reading")   \
  X(std::uint64_t, daemon_connects, kSum, "connections to the daemon's socket")       \
  X(std::uint64_t, daemon_errors, kSum, "failed or broken daemon queries")            \
  X(std::uint64_t, changes_requests, kSum, "?CHANGES requests sent")                  \
  X(std::uint64_t, map_version, kState, "newest view version seen")

struct BridgeCounters {
  EDGECARVE_BRIDGE_FIELDS(EDGECARVE_STATS_ATOMIC)
};

class Bridge {
 public:
  explicit Bridge(const BridgeOptions& options);  // throws OptionError
  ~Bridge();
  Bridge(const Bridge&) = delete;
  Bridge& operator=(const Bridge&) = delete;

  // Binds address:port; returns the port (the chosen one for port 0).
  // Throws InputError.
  int Listen();
  void Start();
  void Stop();
  const BridgeCounters& Counters() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace edgecarve::foxglove
