// The query server: a Unix stream socket served by one epoll thread, all
// sockets non-blocking. Protocol in protocol.h.
//
// Socket: inherited from systemd when it passes one (socket activation,
// sd_listen_fds), else bound at options.socket_path with mode 0660 and the
// configured group. A stale socket left by a dead daemon is replaced; a live
// one (something answers) or a path that is not a socket is refused.
//
// Limits and the slow-client policy: at most max_clients clients (one more
// gets an ERROR and is closed); request lines longer than max_request_bytes
// get an ERROR and are skipped. Requests of a client are read only while its
// queued output is below half of max_output_bytes, so a client that sends
// but does not read just stops being served (TCP-like back-pressure, no
// memory growth). All clients together may hold at most max_output_bytes of
// queued replies beyond the one reply each client can always get: a client
// with output still queued is served only while that total is below the
// bound, so clients that request without reading cannot make the daemon's
// memory grow with their number (bound: max_output_bytes + max_clients times
// one reply). A WATCH event that would push a client's queued output
// above max_output_bytes disconnects that client (counted). Nothing a client
// does can block the core or other clients: the server reads only published
// immutable views and atomic counters through MapQuery.
// Threading: Open/Start/Stop from the owner thread; Broadcast from any thread.
#pragma once

#include <nlohmann/json.hpp>
#include <sys/epoll.h>

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "core/common/stats_fields.h"
#include "daemon/map_ply.h"
#include "daemon/map_view.h"
#include "daemon/options.h"

namespace edgecarve {

// What the server may ask of the rest of the daemon.
class MapQuery {
 public:
  virtual ~MapQuery() = default;
  virtual nlohmann::json Status() const = 0;  // the STATUS object
  virtual nlohmann::json Stats() const = 0;   // the STATS object
  virtual std::shared_ptr<const MapView> View() const = 0;
  virtual std::uint64_t SnapshotSequence() const = 0;  // of the last snapshot written
  virtual void RequestSnapshot() = 0;
};

#define EDGECARVE_SERVER_FIELDS(X)                                                  \
  X(int, clients, kState, "connected clients")                                      \
  X(std::uint64_t, accepted, kSum, "clients accepted")                              \
  X(std::uint64_t, refused_full, kSum, "clients refused over max_clients")          \
  X(std::uint64_t, requests, kSum, "requests read")                                 \
  X(std::uint64_t, errors, kSum, "ERROR replies")                                   \
  X(std::uint64_t, mesh_replies, kSum, "MESH replies")                              \
  X(std::uint64_t, changes_replies, kSum, "CHANGES replies")                        \
  X(std::uint64_t, image_replies, kSum, "IMAGE replies")                            \
  X(std::uint64_t, images_encoded, kSum, "JPEGs encoded (one per picture at most)") \
  X(std::uint64_t, slow_disconnects, kSum, "clients dropped for not reading")       \
  X(std::uint64_t, bytes_out, kSum, "bytes written to clients")

struct ServerCounters {
  EDGECARVE_SERVER_FIELDS(EDGECARVE_STATS_ATOMIC)
};

class Server {
 public:
  Server(const ServerOptions& options, MapQuery* query);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  // Adopts the systemd socket or binds the path; throws InputError.
  void Open();
  void Start();
  void Stop();
  // Queues a line for every client with WATCH enabled.
  void Broadcast(const nlohmann::json& event);

  bool Activated() const { return activated_; }
  const ServerCounters& Counters() const { return counters_; }

 private:
  struct Client {
    int fd = -1;
    std::string in;
    std::string out;
    std::size_t out_offset = 0;
    bool watch = false;
    bool skipping = false;           // discarding the rest of an over-long line
    bool reading = true;             // false while paused for back-pressure
    bool more_to_read = false;       // stopped reading at the input bound
    std::uint32_t events = EPOLLIN;  // current epoll interest
    // A whole-map MESH reply being sent block by block; while it lasts no
    // further request is handled and WATCH events wait in `held`.
    std::unique_ptr<MapPlyStream> stream;
    std::string held;
  };

  void Run();
  void Accept();
  bool Read(Client& client);   // false when the peer is gone
  void Service(int fd);        // flush, handle buffered requests, update interest
  bool Flush(Client& client);  // false on a write error
  // Queues the next blocks of a MESH stream while little output is pending;
  // false when a chunk cannot be read (the reply cannot be completed).
  bool Pump(Client& client);
  void ProcessInput(Client& client);
  void Handle(Client& client, const std::string& line);
  void UpdateInterest(Client& client);
  void Close(int fd);
  void Queue(Client& client, std::string bytes);
  // Whether the client's next request may be handled now (see the header comment).
  bool MayServe(const Client& client) const;
  static std::size_t Pending(const Client& client) { return client.out.size() - client.out_offset; }
  void DeliverBroadcasts();

  ServerOptions options_;
  MapQuery* query_;
  int listen_fd_ = -1;
  int epoll_fd_ = -1;
  int wake_fd_ = -1;  // eventfd: broadcasts and stop
  bool activated_ = false;
  bool bound_path_ = false;
  std::atomic<bool> stop_{false};
  std::unordered_map<int, Client> clients_;
  std::size_t queued_bytes_ = 0;  // sum of Pending() over clients_ (server thread only)
  std::mutex broadcast_mutex_;
  std::vector<std::string> broadcasts_;
  ServerCounters counters_;
  // The JPEG of the last picture asked for (server thread only): each
  // picture is encoded once however many clients ask.
  std::shared_ptr<const CameraPicture> jpeg_picture_;
  std::string jpeg_;
  std::thread thread_;
};

}  // namespace edgecarve
