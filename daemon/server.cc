#include "daemon/server.h"

#include <fcntl.h>
#include <grp.h>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <systemd/sd-daemon.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "core/common/error.h"
#include "core/common/log.h"
#include "daemon/changes.h"
#include "daemon/map_ply.h"
#include "daemon/picture_jpeg.h"
#include "daemon/protocol.h"

namespace edgecarve {
namespace {

constexpr int kWakeTag = -1;
constexpr int kListenTag = -2;
constexpr int kEpollTimeoutMs = 200;  // stop latency when no event arrives
constexpr std::size_t kReadChunk = 4096;

void SetNonBlocking(int fd) {
  const int flags = fcntl(fd, F_GETFL);
  fcntl(fd, F_SETFL, flags | O_NONBLOCK);
}

sockaddr_un UnixAddress(const std::string& path) {
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::memcpy(address.sun_path, path.c_str(), path.size() + 1);
  return address;
}

// True when something accepts connections at `path`.
bool SomeoneListens(const std::string& path) {
  const int fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  const sockaddr_un address = UnixAddress(path);
  const bool live = connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) == 0;
  close(fd);
  return live;
}

std::optional<MapCrop> CropOf(const nlohmann::json& params) {
  if (params.empty()) return std::nullopt;
  for (auto it = params.begin(); it != params.end(); ++it) {
    if (it.key() != "center" && it.key() != "radius") {
      throw InputError("", "MESH: unknown parameter '" + it.key() + "'");
    }
  }
  const auto center = params.find("center");
  const auto radius = params.find("radius");
  if (center == params.end() || radius == params.end()) {
    throw InputError("", "MESH: give both \"center\":[x,y,z] and \"radius\":r");
  }
  if (!center->is_array() || center->size() != 3) {
    throw InputError("", "MESH: \"center\" must be [x,y,z]");
  }
  MapCrop crop;
  for (int k = 0; k < 3; ++k) {
    if (!(*center)[k].is_number()) throw InputError("", "MESH: \"center\" must be numbers");
    crop.center[k] = (*center)[k].get<double>();
  }
  if (!radius->is_number()) throw InputError("", "MESH: \"radius\" must be a number");
  crop.radius_m = radius->get<double>();
  if (!std::isfinite(crop.radius_m) || crop.radius_m <= 0 || !crop.center.allFinite()) {
    throw InputError("", "MESH: \"radius\" must be > 0 and all values finite");
  }
  return crop;
}

}  // namespace

Server::Server(const ServerOptions& options, MapQuery* query) : options_(options), query_(query) {}

Server::~Server() {
  Stop();
  for (auto& [fd, client] : clients_) close(fd);
  clients_.clear();
  if (listen_fd_ >= 0) close(listen_fd_);
  if (bound_path_) unlink(options_.socket_path.c_str());
  if (epoll_fd_ >= 0) close(epoll_fd_);
  if (wake_fd_ >= 0) close(wake_fd_);
}

void Server::Open() {
  const int passed = sd_listen_fds(0);
  if (passed > 0) {
    const int fd = SD_LISTEN_FDS_START;
    if (sd_is_socket_unix(fd, SOCK_STREAM, 1, nullptr, 0) <= 0) {
      throw InputError("systemd socket", "fd 3 is not a listening Unix stream socket");
    }
    listen_fd_ = fd;
    fcntl(fd, F_SETFD, FD_CLOEXEC);
    activated_ = true;
  } else {
    const std::string& path = options_.socket_path;
    struct stat info {};
    if (lstat(path.c_str(), &info) == 0) {
      if (!S_ISSOCK(info.st_mode)) {
        throw InputError(path, "exists and is not a socket; refusing to replace it");
      }
      if (SomeoneListens(path)) throw InputError(path, "another daemon is serving this socket");
      unlink(path.c_str());  // stale socket of a dead daemon
    }
    listen_fd_ = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (listen_fd_ < 0) throw InputError(path, "socket: " + ErrnoText(errno));
    const sockaddr_un address = UnixAddress(path);
    if (bind(listen_fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
      throw InputError(path, "bind: " + ErrnoText(errno));
    }
    bound_path_ = true;
    // Until this chmod the umask applies; connecting needs write permission,
    // which a umask never grants to others, so the window is harmless.
    if (chmod(path.c_str(), 0660) != 0) throw InputError(path, "chmod: " + ErrnoText(errno));
    if (!options_.socket_group.empty()) {
      group entry{};
      group* found = nullptr;
      std::vector<char> buffer(16384);
      getgrnam_r(options_.socket_group.c_str(), &entry, buffer.data(), buffer.size(), &found);
      if (found == nullptr) throw InputError(path, "unknown group '" + options_.socket_group + "'");
      if (chown(path.c_str(), static_cast<uid_t>(-1), found->gr_gid) != 0) {
        throw InputError(path, "chown to group " + options_.socket_group + ": " + ErrnoText(errno));
      }
    }
    if (listen(listen_fd_, 128) != 0) throw InputError(path, "listen: " + ErrnoText(errno));
  }
  SetNonBlocking(listen_fd_);
  epoll_fd_ = epoll_create1(EPOLL_CLOEXEC);
  wake_fd_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (epoll_fd_ < 0 || wake_fd_ < 0)
    throw InputError("server", "epoll/eventfd: " + ErrnoText(errno));
  epoll_event event{};
  event.events = EPOLLIN;
  event.data.fd = kWakeTag;
  epoll_ctl(epoll_fd_, EPOLL_CTL_ADD, wake_fd_, &event);
  event.data.fd = kListenTag;
  epoll_ctl(epoll_fd_, EPOLL_CTL_ADD, listen_fd_, &event);
}

void Server::Start() {
  stop_ = false;
  thread_ = std::thread([this] { Run(); });
}

void Server::Stop() {
  stop_ = true;
  if (wake_fd_ >= 0) {
    const std::uint64_t one = 1;
    [[maybe_unused]] ssize_t n = write(wake_fd_, &one, sizeof one);
  }
  if (thread_.joinable()) thread_.join();
}

void Server::Broadcast(const nlohmann::json& event) {
  {
    std::lock_guard<std::mutex> lock(broadcast_mutex_);
    broadcasts_.push_back(JsonLine(event));
  }
  const std::uint64_t one = 1;
  [[maybe_unused]] ssize_t n = write(wake_fd_, &one, sizeof one);
}

void Server::Run() {
  std::vector<epoll_event> events(64);
  while (!stop_) {
    const int n =
        epoll_wait(epoll_fd_, events.data(), static_cast<int>(events.size()), kEpollTimeoutMs);
    if (n < 0) {
      if (errno == EINTR) continue;
      EC_LOG(kError, "server") << "epoll_wait: " << ErrnoText(errno);
      return;
    }
    for (int i = 0; i < n; ++i) {
      const int tag = events[i].data.fd;
      if (tag == kWakeTag) {
        std::uint64_t value = 0;
        [[maybe_unused]] ssize_t r = read(wake_fd_, &value, sizeof value);
        DeliverBroadcasts();
        continue;
      }
      if (tag == kListenTag) {
        Accept();
        continue;
      }
      auto it = clients_.find(tag);
      if (it == clients_.end()) continue;
      // Read what the peer sent (even if it hung up after sending), then serve.
      bool alive = true;
      if (events[i].events & (EPOLLIN | EPOLLHUP | EPOLLERR)) alive = Read(it->second);
      if (alive) {
        Service(tag);
      } else {
        Close(tag);
      }
    }
  }
}

void Server::Accept() {
  while (true) {
    const int fd = accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) {
      if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
        EC_LOG(kWarning, "server") << "accept: " << ErrnoText(errno);
      }
      return;
    }
    if (static_cast<int>(clients_.size()) >= options_.max_clients) {
      const std::string line =
          ErrorLine("too many clients (limit " + std::to_string(options_.max_clients) + ")");
      [[maybe_unused]] ssize_t n = send(fd, line.data(), line.size(), MSG_NOSIGNAL);
      close(fd);
      counters_.refused_full.fetch_add(1);
      continue;
    }
    Client& client = clients_[fd];
    client.fd = fd;
    epoll_event event{};
    event.events = EPOLLIN;
    event.data.fd = fd;
    epoll_ctl(epoll_fd_, EPOLL_CTL_ADD, fd, &event);
    counters_.accepted.fetch_add(1);
    counters_.clients.store(static_cast<int>(clients_.size()));
    Queue(client, JsonLine(VersionObject()));
    Service(fd);
  }
}

void Server::Close(int fd) {
  epoll_ctl(epoll_fd_, EPOLL_CTL_DEL, fd, nullptr);
  close(fd);
  if (const auto it = clients_.find(fd); it != clients_.end()) queued_bytes_ -= Pending(it->second);
  clients_.erase(fd);
  counters_.clients.store(static_cast<int>(clients_.size()));
}

bool Server::Read(Client& client) {
  if (!client.reading) return true;  // paused: the data waits in the kernel
  char buffer[kReadChunk];
  while (client.in.size() <= static_cast<std::size_t>(options_.max_request_bytes) + kReadChunk) {
    const ssize_t n = recv(client.fd, buffer, sizeof buffer, 0);
    if (n == 0) return false;
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) return true;
      if (errno == EINTR) continue;
      return false;
    }
    client.in.append(buffer, static_cast<std::size_t>(n));
  }
  // The input buffer is bounded: the rest is read after these lines are handled.
  client.more_to_read = true;
  return true;
}

void Server::Service(int fd) {
  // Alternate flushing and handling until the client is paused, idle or gone.
  for (int round = 0; round < 64; ++round) {
    auto it = clients_.find(fd);
    if (it == clients_.end()) return;
    Client& client = it->second;
    if (!Pump(client) || !Flush(client)) {
      Close(fd);
      return;
    }
    const std::size_t before = client.in.size();
    ProcessInput(client);
    if (client.more_to_read && client.reading) {
      client.more_to_read = false;
      if (!Read(client)) {
        Close(fd);
        return;
      }
    }
    if (!Pump(client) || !Flush(client)) {
      Close(fd);
      return;
    }
    UpdateInterest(client);
    if (client.stream && Pending(client) == 0) continue;  // the socket took everything: more
    if (client.in.size() == before && !client.more_to_read) return;
  }
}

bool Server::MayServe(const Client& client) const {
  if (client.stream) return false;  // replies stay in request order
  const std::size_t pending = Pending(client);
  if (pending >= static_cast<std::size_t>(options_.max_output_bytes / 2)) return false;
  return pending == 0 || queued_bytes_ < static_cast<std::size_t>(options_.max_output_bytes);
}

void Server::ProcessInput(Client& client) {
  const std::size_t max_line = static_cast<std::size_t>(options_.max_request_bytes);
  std::size_t start = 0;
  while (MayServe(client)) {
    const std::size_t newline = client.in.find('\n', start);
    if (newline == std::string::npos) {
      if (client.in.size() - start > max_line) {
        if (!client.skipping) {
          counters_.errors.fetch_add(1);
          Queue(client,
                ErrorLine("request longer than " + std::to_string(max_line) + " bytes, ignored"));
        }
        client.skipping = true;
        start = client.in.size();
      }
      break;
    }
    const std::string line = client.in.substr(start, newline - start);
    start = newline + 1;
    if (client.skipping) {
      client.skipping = false;  // the tail of an over-long line
      continue;
    }
    if (line.size() > max_line) {
      counters_.errors.fetch_add(1);
      Queue(client,
            ErrorLine("request longer than " + std::to_string(max_line) + " bytes, ignored"));
      continue;
    }
    if (line.empty() || line == "\r") continue;
    Handle(client, line);
  }
  client.in.erase(0, start);
  // Paused with requests still buffered: no reading until the output drains.
  client.reading = MayServe(client);
}

void Server::Handle(Client& client, const std::string& line) {
  counters_.requests.fetch_add(1);
  try {
    const Request request = ParseRequest(line);
    // Only MESH, CHANGES and WATCH take parameters; silently ignoring them elsewhere
    // would let a client believe, e.g., that ?SNAPSHOT={"path":...} wrote there.
    if (!request.params.empty() && request.name != "MESH" && request.name != "WATCH" &&
        request.name != "CHANGES") {
      throw InputError("", request.name + " takes no parameters");
    }
    if (request.name == "VERSION") {
      Queue(client, JsonLine(VersionObject()));
    } else if (request.name == "STATUS") {
      Queue(client, JsonLine(query_->Status()));
    } else if (request.name == "STATS") {
      nlohmann::json stats = query_->Stats();
      nlohmann::json& json = stats["server"];
      const ServerCounters& from = counters_;
      EDGECARVE_SERVER_FIELDS(EDGECARVE_STATS_JSON_ATOMIC)
      Queue(client, JsonLine(stats));
    } else if (request.name == "SNAPSHOT") {
      query_->RequestSnapshot();
      Queue(client, JsonLine({{"class", "SNAPSHOT_REQUEST"}, {"queued", true}}));
    } else if (request.name == "WATCH") {
      for (auto it = request.params.begin(); it != request.params.end(); ++it) {
        if (it.key() != "enable")
          throw InputError("", "WATCH: unknown parameter '" + it.key() + "'");
      }
      const auto enable = request.params.find("enable");
      if (enable != request.params.end()) {
        if (!enable->is_boolean()) throw InputError("", "WATCH: \"enable\" must be true or false");
        client.watch = enable->get<bool>();
      } else {
        client.watch = true;
      }
      Queue(client, JsonLine({{"class", "WATCH"}, {"enable", client.watch}}));
    } else if (request.name == "CHANGES") {
      // Bounded by max_mesh_bytes like a cropped MESH reply, and built at once.
      const ChangesRequest changes = ParseChangesRequest(request.params, options_.max_mesh_bytes);
      std::string reply = EncodeChanges(*query_->View(), changes);
      counters_.changes_replies.fetch_add(1);
      Queue(client, std::move(reply));
    } else if (request.name == "IMAGE") {
      const std::shared_ptr<const MapView> view = query_->View();
      if (!view->picture) throw InputError("", "IMAGE: no frame processed yet");
      if (view->picture != jpeg_picture_) {
        jpeg_ = EncodePictureJpeg(*view->picture);
        jpeg_picture_ = view->picture;
        counters_.images_encoded.fetch_add(1);
      }
      const CameraPicture& picture = *view->picture;
      nlohmann::json header = {{"class", "IMAGE"},
                               {"bytes", jpeg_.size()},
                               {"format", "jpeg"},
                               {"time_ns", picture.time_ns},
                               {"sequence", picture.sequence},
                               {"width", picture.image.width},
                               {"height", picture.image.height},
                               {"edge_points", picture.edge_points.size()}};
      counters_.image_replies.fetch_add(1);
      Queue(client, JsonLine(header) + jpeg_);
    } else if (request.name == "MESH") {
      const std::optional<MapCrop> crop = CropOf(request.params);
      const std::shared_ptr<const MapView> view = query_->View();
      const PlyMetadata metadata = MapMetadata(*view, query_->SnapshotSequence());
      // The whole map is streamed from the view, one piece file at a time as
      // the client reads, so its size costs no memory and is not capped; a
      // crop is encoded at once, within max_mesh_bytes.
      std::unique_ptr<MapPlyStream> stream;
      std::optional<std::string> bytes;
      if (!crop) {
        stream = std::make_unique<MapPlyStream>(view, metadata);
        bytes = std::string();
      } else {
        bytes = EncodeMapPly(*view, metadata, crop, options_.max_mesh_bytes);
      }
      if (!bytes) {
        counters_.errors.fetch_add(1);
        Queue(client, ErrorLine("mesh part larger than max_mesh_bytes (" +
                                std::to_string(options_.max_mesh_bytes) +
                                "); ask for a smaller radius, or for the whole map with ?MESH;"));
        return;
      }
      nlohmann::json header = {{"class", "MESH"},
                               {"bytes", stream ? stream->Bytes() : bytes->size()},
                               {"format", "ply_binary_little_endian"},
                               {"frames", view->frames},
                               {"time_ns", view->time_ns},
                               {"version", view->version},
                               {"frame", view->frame},
                               {"cropped", crop.has_value()}};
      if (view->origin.valid) {
        header["origin"] = {view->origin.latitude_deg, view->origin.longitude_deg,
                            view->origin.altitude_m};
      }
      counters_.mesh_replies.fetch_add(1);
      Queue(client, JsonLine(header) + *bytes);
      client.stream = std::move(stream);
    } else {
      throw InputError("", "Unrecognized request '" + line.substr(0, 80) + "'");
    }
  } catch (const InputError& e) {
    counters_.errors.fetch_add(1);
    Queue(client, ErrorLine(e.what()));
  } catch (const std::exception& e) {
    counters_.errors.fetch_add(1);
    Queue(client, ErrorLine(std::string("internal error: ") + e.what()));
  }
}

void Server::Queue(Client& client, std::string bytes) {
  queued_bytes_ += bytes.size();
  if (client.out_offset == client.out.size()) {
    client.out = std::move(bytes);
    client.out_offset = 0;
  } else {
    client.out += bytes;
  }
}

bool Server::Flush(Client& client) {
  while (client.out_offset < client.out.size()) {
    const ssize_t n = send(client.fd, client.out.data() + client.out_offset,
                           client.out.size() - client.out_offset, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) break;
      if (errno == EINTR) continue;
      return false;
    }
    client.out_offset += static_cast<std::size_t>(n);
    queued_bytes_ -= static_cast<std::size_t>(n);
    counters_.bytes_out.fetch_add(static_cast<std::uint64_t>(n));
  }
  if (client.out_offset == client.out.size()) {
    client.out.clear();
    client.out_offset = 0;
  } else if (client.out_offset > (1U << 20)) {
    client.out.erase(0, client.out_offset);  // reclaim the sent prefix of large buffers
    client.out_offset = 0;
  }
  client.reading = MayServe(client);
  return true;
}

bool Server::Pump(Client& client) {
  constexpr std::size_t kBlock = 256 * 1024;
  while (client.stream && Pending(client) < kBlock) {
    std::string block;
    bool more = false;
    try {
      more = client.stream->Next(&block, kBlock);
    } catch (const std::exception& e) {
      // The header announced the size: the reply cannot be completed.
      EC_LOG(kWarning, "server") << "mesh reply abandoned, closing the client: " << e.what();
      return false;
    }
    Queue(client, std::move(block));
    if (!more) {
      client.stream.reset();
      if (!client.held.empty()) Queue(client, std::move(client.held));
      client.held.clear();
      client.reading = MayServe(client);
    }
  }
  return true;
}

void Server::UpdateInterest(Client& client) {
  const bool want_write = client.out_offset < client.out.size() || client.stream != nullptr;
  const std::uint32_t events = (client.reading ? EPOLLIN : 0U) | (want_write ? EPOLLOUT : 0U);
  if (events == client.events) return;
  client.events = events;
  epoll_event event{};
  event.events = events;
  event.data.fd = client.fd;
  epoll_ctl(epoll_fd_, EPOLL_CTL_MOD, client.fd, &event);
}

void Server::DeliverBroadcasts() {
  std::vector<std::string> lines;
  {
    std::lock_guard<std::mutex> lock(broadcast_mutex_);
    lines.swap(broadcasts_);
  }
  std::vector<int> slow;
  for (const std::string& line : lines) {
    for (auto& [fd, client] : clients_) {
      if (!client.watch) continue;
      const std::size_t pending = client.out.size() - client.out_offset + client.held.size();
      if (pending + line.size() > static_cast<std::size_t>(options_.max_output_bytes)) {
        slow.push_back(fd);
        continue;
      }
      if (client.stream) {  // not inside the binary reply
        client.held += line;
        continue;
      }
      client.out += line;
      queued_bytes_ += line.size();
    }
  }
  for (int fd : slow) {
    if (clients_.count(fd) == 0) continue;
    counters_.slow_disconnects.fetch_add(1);
    EC_LOG(kInfo, "server") << "disconnecting a client that stopped reading";
    Close(fd);
  }
  std::vector<int> fds;
  for (auto& [fd, client] : clients_) {
    if (client.watch) fds.push_back(fd);
  }
  for (int fd : fds) Service(fd);
}

}  // namespace edgecarve
