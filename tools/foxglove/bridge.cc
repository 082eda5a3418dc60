#include "tools/foxglove/bridge.h"

#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <set>
#include <vector>

#include "core/common/error.h"
#include "core/common/log.h"
#include "tools/ctl/changes_reply.h"
#include "tools/ctl/query_client.h"
#include "tools/foxglove/scene_encoding.h"
#include "tools/foxglove/ws_protocol.h"

namespace edgecarve::foxglove {
namespace {

using WsServer = websocketpp::server<websocketpp::config::asio>;
using Handle = websocketpp::connection_hdl;

enum ChannelId : std::uint32_t {
  kMesh = 1,
  kTransform = 2,
  kTrajectory = 3,
  kStatus = 4,
  kStats = 5,
  kLog = 6,
  kImage = 7,
};

constexpr DurationNs kQueryTimeoutNs = 10 * kNanosPerSecond;
constexpr std::size_t kRecentLogs = 32;  // log messages a new log subscriber gets

std::vector<Channel> Channels() {
  const std::string object_schema = R"({"type":"object","properties":{"class":{"type":"string"}}})";
  return {
      {kMesh, "/edgecarve/mesh", "protobuf", "foxglove.SceneUpdate",
       SchemaBase64("foxglove.SceneUpdate"), "protobuf"},
      {kTransform, "/tf", "protobuf", "foxglove.FrameTransform",
       SchemaBase64("foxglove.FrameTransform"), "protobuf"},
      {kTrajectory, "/edgecarve/trajectory", "protobuf", "foxglove.PosesInFrame",
       SchemaBase64("foxglove.PosesInFrame"), "protobuf"},
      {kStatus, "/edgecarve/status", "json", "edgecarve.Status", object_schema, "jsonschema"},
      {kStats, "/edgecarve/stats", "json", "edgecarve.Stats", object_schema, "jsonschema"},
      {kLog, "/edgecarve/log", "protobuf", "foxglove.Log", SchemaBase64("foxglove.Log"),
       "protobuf"},
      {kImage, "/edgecarve/image", "protobuf", "foxglove.CompressedImage",
       SchemaBase64("foxglove.CompressedImage"), "protobuf"},
  };
}

// A mesh subscription: (connection serial, subscription id).
using SubKey = std::pair<std::uint64_t, std::uint32_t>;

struct MeshCursor {
  std::uint64_t requested = 0;  // the daemon thread has posted parts up to here
  std::uint64_t delivered = 0;  // the WebSocket thread has queued parts up to here
};

}  // namespace

class Bridge::Impl {
 public:
  explicit Impl(const BridgeOptions& options) : options_(options), channels_(Channels()) {
    options_.Check();
    server_.init_asio();
    server_.set_reuse_addr(true);
    server_.clear_access_channels(websocketpp::log::alevel::all);
    server_.clear_error_channels(websocketpp::log::elevel::all);
    server_.set_max_message_size(static_cast<std::size_t>(options_.max_client_message_bytes));
    server_.set_max_http_body_size(static_cast<std::size_t>(options_.max_client_message_bytes));
    server_.set_socket_init_handler([this](Handle, boost::asio::ip::tcp::socket& socket) {
      if (options_.socket_send_buffer > 0) {
        boost::system::error_code ignored;
        socket.set_option(boost::asio::socket_base::send_buffer_size(options_.socket_send_buffer),
                          ignored);
      }
    });
    server_.set_validate_handler([this](Handle h) { return Validate(h); });
    server_.set_open_handler([this](Handle h) { Open(h); });
    server_.set_close_handler([this](Handle h) { Closed(h); });
    server_.set_message_handler([this](Handle h, WsServer::message_ptr m) { Message(h, m); });
  }

  int Listen() {
    websocketpp::lib::error_code ec;
    boost::system::error_code parse_error, endpoint_error;
    const auto address = boost::asio::ip::make_address(options_.address, parse_error);
    if (parse_error) {
      throw InputError(options_.address, "not an IP address: " + parse_error.message());
    }
    server_.listen(
        boost::asio::ip::tcp::endpoint(address, static_cast<unsigned short>(options_.port)), ec);
    if (ec) {
      throw InputError(options_.address + ":" + std::to_string(options_.port),
                       "listen: " + ec.message());
    }
    server_.start_accept(ec);
    if (ec) throw InputError(options_.address, "accept: " + ec.message());
    const auto endpoint = server_.get_local_endpoint(endpoint_error);
    if (endpoint_error) {
      throw InputError(options_.address, "local endpoint: " + endpoint_error.message());
    }
    return endpoint.port();
  }

  void Start() {
    ws_thread_ = std::thread([this] { server_.run(); });
    daemon_thread_ = std::thread([this] { DaemonLoop(); });
  }

  void Stop() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stopping_) return;
      stopping_ = true;
    }
    wake_.notify_all();
    if (daemon_thread_.joinable()) daemon_thread_.join();
    if (!ws_thread_.joinable()) return;
    boost::asio::post(server_.get_io_service(), [this] {
      websocketpp::lib::error_code ec;
      server_.stop_listening(ec);
      for (auto& [serial, connection] : connections_) {
        server_.close(connection.handle, websocketpp::close::status::going_away, "stopping", ec);
      }
      // Viewers that do not answer the close handshake do not hold the exit.
      auto timer = std::make_shared<boost::asio::steady_timer>(server_.get_io_service(),
                                                               std::chrono::milliseconds(500));
      timer->async_wait([this, timer](const boost::system::error_code&) { server_.stop(); });
    });
    ws_thread_.join();
  }

  const BridgeCounters& Counters() const { return counters_; }

 private:
  struct Connection {
    Handle handle;
    std::map<std::uint32_t, std::uint32_t> subscriptions;  // id -> channel
    TimestampNs last_empty_ns = 0;  // monotonic time its send queue was last seen empty
  };

  // ---- WebSocket thread ----------------------------------------------------

  bool Validate(Handle h) {
    WsServer::connection_ptr con = server_.get_con_from_hdl(h);
    const std::vector<std::string>& wanted = con->get_requested_subprotocols();
    const bool speaks = std::find(wanted.begin(), wanted.end(), kSubprotocol) != wanted.end();
    if (!speaks || connections_.size() >= static_cast<std::size_t>(options_.max_viewers)) {
      counters_.refused.fetch_add(1);
      con->set_status(speaks ? websocketpp::http::status_code::service_unavailable
                             : websocketpp::http::status_code::bad_request);
      return false;
    }
    con->select_subprotocol(kSubprotocol);
    return true;
  }

  void Open(Handle h) {
    const std::uint64_t serial = ++next_serial_;
    connections_[serial] = Connection{h, {}, MonotonicNowNs()};
    serial_of_[h] = serial;
    counters_.viewers.store(connections_.size());
    counters_.viewers_total.fetch_add(1);
    websocketpp::lib::error_code ec;
    server_.send(h, ServerInfoJson("edgecarve-" + std::to_string(serial)),
                 websocketpp::frame::opcode::text, ec);
    server_.send(h, AdvertiseJson(channels_), websocketpp::frame::opcode::text, ec);
  }

  void Closed(Handle h) {
    const auto it = serial_of_.find(h);
    if (it == serial_of_.end()) return;
    const std::uint64_t serial = it->second;
    serial_of_.erase(it);
    for (const auto& [id, channel] : connections_[serial].subscriptions) {
      if (channel == kImage) image_subscribers_.fetch_sub(1);
    }
    connections_.erase(serial);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (auto c = cursors_.begin(); c != cursors_.end();) {
        c = c->first.first == serial ? cursors_.erase(c) : std::next(c);
      }
    }
    counters_.viewers.store(connections_.size());
  }

  void CloseForError(Handle h, const std::string& why) {
    counters_.protocol_errors.fetch_add(1);
    websocketpp::lib::error_code ec;
    server_.send(h, StatusJson(2, why), websocketpp::frame::opcode::text, ec);
    server_.close(h, websocketpp::close::status::protocol_error, why.substr(0, 120), ec);
  }

  void Message(Handle h, const WsServer::message_ptr& message) {
    const auto it = serial_of_.find(h);
    if (it == serial_of_.end()) return;
    const std::uint64_t serial = it->second;
    Connection& connection = connections_.at(serial);
    if (message->get_opcode() != websocketpp::frame::opcode::text) {
      CloseForError(h, "this server accepts no client binary messages (no client publishing)");
      return;
    }
    ClientRequest request;
    try {
      request = ParseClientText(message->get_payload());
    } catch (const InputError& e) {
      CloseForError(h, e.what());
      return;
    }
    websocketpp::lib::error_code ec;
    if (const auto* subscribe = std::get_if<Subscribe>(&request)) {
      for (const auto& [id, channel] : subscribe->subscriptions) {
        if (channel < kMesh || channel > kImage || connection.subscriptions.count(id) != 0) {
          server_.send(h,
                       StatusJson(1, "subscription " + std::to_string(id) + " to channel " +
                                         std::to_string(channel) + " refused"),
                       websocketpp::frame::opcode::text, ec);
          continue;
        }
        connection.subscriptions[id] = channel;
        if (channel == kImage) image_subscribers_.fetch_add(1);
        if (channel == kLog) {
          for (const auto& [time_ns, payload] : recent_logs_) {
            TrySend(connection, id, time_ns, *payload);
          }
        }
        if (channel == kMesh) {
          std::lock_guard<std::mutex> lock(mutex_);
          cursors_[{serial, id}] = MeshCursor{};  // a new subscriber gets the whole map once
          poll_now_ = true;                       // without waiting for the next poll
        }
      }
      wake_.notify_all();
    } else if (const auto* unsubscribe = std::get_if<Unsubscribe>(&request)) {
      for (const std::uint32_t id : unsubscribe->subscription_ids) {
        const auto sub = connection.subscriptions.find(id);
        if (sub == connection.subscriptions.end()) continue;
        if (sub->second == kImage) image_subscribers_.fetch_sub(1);
        connection.subscriptions.erase(sub);
        std::lock_guard<std::mutex> lock(mutex_);
        cursors_.erase({serial, id});
      }
    } else {
      server_.send(h,
                   StatusJson(1, "unsupported operation '" + std::get<Unsupported>(request).op +
                                     "' ignored"),
                   websocketpp::frame::opcode::text, ec);
    }
  }

  // Queues one message frame unless the viewer's unsent bytes would exceed
  // the bound; a viewer over the bound for stall_disconnect_s is closed.
  bool TrySend(Connection& connection, std::uint32_t subscription, std::uint64_t time_ns,
               const std::string& payload) {
    websocketpp::lib::error_code ec;
    WsServer::connection_ptr con = server_.get_con_from_hdl(connection.handle, ec);
    if (ec || !con || con->get_state() != websocketpp::session::state::open) return false;
    const std::size_t frame_bytes = payload.size() + 13;
    // websocketpp moves its whole queue into one write when the previous
    // write completes, so a viewer that reads sees an empty queue often; one
    // whose queue has not been empty for stall_disconnect_s is not reading.
    const std::size_t queued = con->get_buffered_amount();
    const TimestampNs now = MonotonicNowNs();
    if (queued == 0) connection.last_empty_ns = now;
    if (now - connection.last_empty_ns >
        static_cast<DurationNs>(options_.stall_disconnect_s * kNanosPerSecond)) {
      counters_.stall_disconnects.fetch_add(1);
      counters_.dropped_messages.fetch_add(1);
      connection.last_empty_ns = now;  // counted once; the close completes asynchronously
      EC_LOG(kWarning, "foxglove") << "disconnecting a viewer that does not read (queue not "
                                      "drained for "
                                   << options_.stall_disconnect_s << " s)";
      server_.close(connection.handle, websocketpp::close::status::policy_violation,
                    "not reading: send queue not drained", ec);
      return false;
    }
    // One message always fits an empty queue, so a message larger than the
    // bound still reaches a viewer that reads.
    if (queued > 0 && queued + frame_bytes > static_cast<std::size_t>(options_.max_queue_bytes)) {
      counters_.dropped_messages.fetch_add(1);
      return false;
    }
    con->send(MessageDataFrame(subscription, time_ns, payload), websocketpp::frame::opcode::binary);
    counters_.messages_sent.fetch_add(1);
    counters_.bytes_sent.fetch_add(frame_bytes);
    return true;
  }

  // Every subscriber of a channel (not the mesh, whose parts follow cursors).
  void Broadcast(std::uint32_t channel, std::uint64_t time_ns,
                 const std::shared_ptr<const std::string>& payload) {
    if (channel == kLog) {
      recent_logs_.emplace_back(time_ns, payload);
      if (recent_logs_.size() > kRecentLogs) recent_logs_.pop_front();
    }
    for (auto& [serial, connection] : connections_) {
      for (const auto& [id, subscribed] : connection.subscriptions) {
        if (subscribed == channel) TrySend(connection, id, time_ns, *payload);
      }
    }
  }

  // A mesh part (from -> to) for the subscribers that have exactly `from`.
  void DeliverMesh(const std::vector<SubKey>& keys, std::uint64_t from, std::uint64_t to,
                   std::uint64_t time_ns, const std::shared_ptr<const std::string>& payload) {
    for (const SubKey& key : keys) {
      const auto connection = connections_.find(key.first);
      if (connection == connections_.end()) continue;
      const auto sub = connection->second.subscriptions.find(key.second);
      if (sub == connection->second.subscriptions.end() || sub->second != kMesh) continue;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        const auto cursor = cursors_.find(key);
        if (cursor == cursors_.end()) continue;
        if (cursor->second.delivered != from) {
          // Not a continuation (an earlier part was dropped, or a new daemon
          // session began): ask again from what the viewer has.
          cursor->second.requested = cursor->second.delivered;
          continue;
        }
      }
      const bool sent =
          payload->empty() || TrySend(connection->second, key.second, time_ns, *payload);
      std::lock_guard<std::mutex> lock(mutex_);
      const auto cursor = cursors_.find(key);
      if (cursor == cursors_.end()) continue;
      if (sent) {
        cursor->second.delivered = to;
      } else {
        cursor->second.requested = cursor->second.delivered;  // sent again later
      }
    }
  }

  // ---- daemon thread -------------------------------------------------------

  void Post(std::function<void()> work) {
    boost::asio::post(server_.get_io_service(), std::move(work));
  }

  void PostBroadcast(std::uint32_t channel, std::uint64_t time_ns, std::string payload) {
    auto shared = std::make_shared<const std::string>(std::move(payload));
    Post([this, channel, time_ns, shared] { Broadcast(channel, time_ns, shared); });
  }

  void PostLog(int level, const std::string& message) {
    if (level >= 3) {
      EC_LOG(kWarning, "foxglove") << message;
    } else {
      EC_LOG(kInfo, "foxglove") << message;
    }
    const TimestampNs now = RealtimeNowNs();
    PostBroadcast(kLog, static_cast<std::uint64_t>(now),
                  EncodeLog(now, level, "edgecarve-foxglove", message));
  }

  // Sleeps until `deadline` (monotonic) or a stop/wake; false when stopping.
  bool SleepUntil(TimestampNs deadline) {
    std::unique_lock<std::mutex> lock(mutex_);
    wake_.wait_for(lock,
                   std::chrono::nanoseconds(std::max<DurationNs>(deadline - MonotonicNowNs(), 0)),
                   [this] { return stopping_ || poll_now_; });
    poll_now_ = false;
    return !stopping_;
  }

  bool Stopping() {
    std::lock_guard<std::mutex> lock(mutex_);
    return stopping_;
  }

  void DaemonLoop() {
    while (!Stopping()) {
      try {
        QueryClient client;
        client.Connect(options_.socket_path, kQueryTimeoutNs);
        counters_.daemon_connects.fetch_add(1);
        PostLog(2, "connected to edgecarved at " + options_.socket_path);
        Session(client);
      } catch (const InputError& e) {
        counters_.daemon_errors.fetch_add(1);
        if (Stopping()) break;
        PostLog(3, std::string("daemon: ") + e.what() + "; retrying");
      }
      // A new daemon session starts from nothing: every viewer gets the map
      // again. Posted, so that it follows every part of the old session.
      Post([this] {
        std::lock_guard<std::mutex> lock(mutex_);
        for (auto& [key, cursor] : cursors_) cursor = MeshCursor{};
      });
      head_ = 0;
      trajectory_.clear();
      if (!SleepUntil(MonotonicNowNs() +
                      static_cast<DurationNs>(options_.reconnect_period_s * kNanosPerSecond))) {
        break;
      }
    }
  }

  // One line of the traffic counters (docs/FOXGLOVE.md measures with it).
  void Report(TimestampNs now) {
    const std::uint64_t bytes = counters_.bytes_sent.load();
    const double seconds = static_cast<double>(now - report_last_ns_) / kNanosPerSecond;
    EC_LOG(kInfo, "foxglove") << "report: viewers " << counters_.viewers.load() << ", map version "
                              << counters_.map_version.load() << ", bytes sent " << bytes << " ("
                              << static_cast<std::uint64_t>(
                                     seconds > 0 ? (bytes - report_last_bytes_) / seconds : 0)
                              << " B/s), messages " << counters_.messages_sent.load()
                              << ", dropped " << counters_.dropped_messages.load();
    report_last_ns_ = now;
    report_last_bytes_ = bytes;
  }

  void Session(QueryClient& client) {
    TimestampNs next_status = 0;
    TimestampNs next_report = MonotonicNowNs();
    const auto report_ns = static_cast<DurationNs>(options_.report_period_s * kNanosPerSecond);
    const auto poll_ns = static_cast<DurationNs>(options_.poll_period_s * kNanosPerSecond);
    const auto status_ns = static_cast<DurationNs>(options_.status_period_s * kNanosPerSecond);
    const DurationNs image_ns =
        options_.image_rate_hz > 0
            ? static_cast<DurationNs>(kNanosPerSecond / options_.image_rate_hz)
            : 0;
    TimestampNs next_image = 0;
    while (!Stopping()) {
      const TimestampNs tick = MonotonicNowNs();
      PollChanges(client);
      if (tick >= next_status) {
        next_status = tick + status_ns;
        PollStatus(client);
      }
      if (image_ns > 0 && tick >= next_image && image_subscribers_.load() > 0) {
        next_image = tick + image_ns;
        PollImage(client);
      }
      if (report_ns > 0 && tick >= next_report) {
        next_report = tick + report_ns;
        Report(tick);
      }
      if (!SleepUntil(tick + poll_ns)) return;
    }
  }

  void PollChanges(QueryClient& client) {
    // Subscribers grouped by the version they have been sent up to.
    std::map<std::uint64_t, std::vector<SubKey>> groups;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (const auto& [key, cursor] : cursors_) groups[cursor.requested].push_back(key);
    }
    groups.try_emplace(head_);  // the pose and trajectory follow the newest version
    const std::uint64_t head_before = head_;
    for (const auto& [from, keys] : groups) {
      counters_.changes_requests.fetch_add(1);
      const ChangesReply reply =
          FetchChanges(client, from, options_.changes_max_bytes, kQueryTimeoutNs);
      const auto time_ns = reply.header.value("time_ns", TimestampNs{0});
      const std::uint64_t stamp =
          static_cast<std::uint64_t>(time_ns > 0 ? time_ns : RealtimeNowNs());
      if (from == head_before) UpdatePose(reply);
      counters_.map_version.store(std::max(counters_.map_version.load(), reply.version));
      if (keys.empty()) continue;
      std::vector<const ChangedMesh*> meshes;
      for (const ChangedMesh& mesh : reply.frozen) meshes.push_back(&mesh);
      if (reply.live) meshes.push_back(&*reply.live);
      const bool delete_all = from == 0 || reply.reset;
      MeshStyle style{options_.color, options_.height_min_m, options_.height_max_m,
                      reply.header.value("frame", std::string()) == "kitti_odometry"};
      auto payload = std::make_shared<const std::string>(
          meshes.empty() && !delete_all ? std::string()
                                        : EncodeSceneUpdate(meshes, static_cast<TimestampNs>(stamp),
                                                            reply.version, style, delete_all));
      {
        std::lock_guard<std::mutex> lock(mutex_);
        for (const SubKey& key : keys) {
          const auto cursor = cursors_.find(key);
          if (cursor != cursors_.end() && cursor->second.requested == from) {
            cursor->second.requested = reply.version;
          }
        }
      }
      const std::uint64_t to = reply.version;
      Post([this, keys, from, to, stamp, payload] { DeliverMesh(keys, from, to, stamp, payload); });
    }
  }

  void UpdatePose(const ChangesReply& reply) {
    head_ = reply.version;
    for (const ReplyPose& pose : reply.poses) {
      if (!trajectory_.empty() && pose.time_ns <= trajectory_.back().time_ns) continue;
      trajectory_.push_back(pose);
      trajectory_changed_ = true;
    }
    if (trajectory_.size() > static_cast<std::size_t>(options_.max_trajectory_poses)) {
      // Thin the older half to every other pose: bounded, dense near the car.
      std::vector<ReplyPose> thinned;
      const std::size_t half = trajectory_.size() / 2;
      for (std::size_t i = 0; i < trajectory_.size(); ++i) {
        if (i >= half || i % 2 == 0) thinned.push_back(trajectory_[i]);
      }
      trajectory_.swap(thinned);
    }
    if (reply.camera && reply.camera->time_ns != last_camera_ns_) {
      last_camera_ns_ = reply.camera->time_ns;
      PostBroadcast(kTransform, static_cast<std::uint64_t>(reply.camera->time_ns),
                    EncodeFrameTransform(*reply.camera));
    }
  }

  // The newest camera image, when it is newer than the last one sent.
  void PollImage(QueryClient& client) {
    client.Send("?IMAGE;");
    const std::optional<std::string> line = client.ReadLine(kQueryTimeoutNs);
    if (!line) throw InputError(options_.socket_path, "timed out waiting for a reply");
    const nlohmann::json header = nlohmann::json::parse(*line, nullptr, false);
    if (header.is_discarded() || !header.is_object()) {
      throw InputError(options_.socket_path, "malformed reply: " + line->substr(0, 200));
    }
    if (header.value("class", "") != "IMAGE") return;  // no frame yet
    const std::string jpeg =
        client.ReadBytes(header.at("bytes").get<std::size_t>(), kQueryTimeoutNs);
    const auto time_ns = header.value("time_ns", TimestampNs{0});
    if (time_ns == last_image_ns_) return;
    last_image_ns_ = time_ns;
    PostBroadcast(kImage, static_cast<std::uint64_t>(time_ns),
                  EncodeCompressedImage(time_ns, jpeg));
  }

  void PollStatus(QueryClient& client) {
    const TimestampNs now = RealtimeNowNs();
    for (const char* request : {"?STATUS;", "?STATS;"}) {
      client.Send(request);
      const std::optional<std::string> line = client.ReadLine(kQueryTimeoutNs);
      if (!line) throw InputError(options_.socket_path, "timed out waiting for a reply");
      nlohmann::json reply = nlohmann::json::parse(*line, nullptr, false);
      if (reply.is_discarded() || !reply.is_object()) {
        throw InputError(options_.socket_path, "malformed reply: " + line->substr(0, 200));
      }
      const bool status = reply.value("class", "") == "STATUS";
      if (status) {
        const std::string state = reply.value("state", "");
        if (state != last_state_) {
          if (!last_state_.empty()) PostLog(2, "edgecarved: " + last_state_ + " -> " + state);
          last_state_ = state;
        }
      } else {
        nlohmann::json& json = reply["bridge"];
        const BridgeCounters& from = counters_;
        EDGECARVE_BRIDGE_FIELDS(EDGECARVE_STATS_JSON_ATOMIC)
      }
      PostBroadcast(status ? kStatus : kStats, static_cast<std::uint64_t>(now),
                    reply.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
    }
    if (trajectory_changed_) {
      trajectory_changed_ = false;
      PostBroadcast(kTrajectory, static_cast<std::uint64_t>(trajectory_.back().time_ns),
                    EncodePosesInFrame(trajectory_, trajectory_.back().time_ns));
    }
  }

  BridgeOptions options_;
  const std::vector<Channel> channels_;
  BridgeCounters counters_;
  WsServer server_;

  // WebSocket thread only.
  std::uint64_t next_serial_ = 0;
  std::map<std::uint64_t, Connection> connections_;
  // The newest log messages (time, payload), sent to a viewer when it
  // subscribes to the log, so that one that comes late still sees what
  // happened (at most kRecentLogs).
  std::deque<std::pair<std::uint64_t, std::shared_ptr<const std::string>>> recent_logs_;
  std::map<Handle, std::uint64_t, std::owner_less<Handle>> serial_of_;

  // Daemon thread only.
  std::uint64_t head_ = 0;
  std::vector<ReplyPose> trajectory_;
  bool trajectory_changed_ = false;
  TimestampNs last_camera_ns_ = 0;
  TimestampNs last_image_ns_ = 0;
  std::string last_state_;
  TimestampNs report_last_ns_ = 0;
  std::uint64_t report_last_bytes_ = 0;

  // Shared (see the class comment).
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stopping_ = false;
  bool poll_now_ = false;  // a new mesh subscriber: poll before the period ends
  std::map<SubKey, MeshCursor> cursors_;
  std::atomic<int> image_subscribers_{0};  // written by the WebSocket thread

  std::thread ws_thread_;
  std::thread daemon_thread_;
};

Bridge::Bridge(const BridgeOptions& options) : impl_(std::make_unique<Impl>(options)) {}
Bridge::~Bridge() { Stop(); }
int Bridge::Listen() { return impl_->Listen(); }
void Bridge::Start() { impl_->Start(); }
void Bridge::Stop() { impl_->Stop(); }
const BridgeCounters& Bridge::Counters() const { return impl_->Counters(); }

}  // namespace edgecarve::foxglove
