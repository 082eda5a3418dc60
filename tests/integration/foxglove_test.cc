// edgecarve-foxglove end to end: a real edgecarved replays a generated drive
// (paced, so the map grows while viewers watch), edgecarve-foxglove serves it,
// and Foxglove's official client library (@foxglove/ws-protocol, run by node;
// tests/integration/foxglove/viewer.js) rebuilds the mesh from the SceneUpdate
// messages, decoded with @foxglove/schemas' definitions. The rebuilt mesh must
// be the daemon's (`edgecarvectl mesh` of the final version) triangle for
// triangle. A second test adds hostile viewers: one that never reads, clients
// sending garbage, and 16 viewers at once; the bridge must stay within its
// memory bound and every well-behaved viewer must still get the whole map.
//
// The npm packages live in the build tree (never the source tree): CI
// (.ci/run, tools/edgecarve-quickstart) installs them and sets
// EDGECARVE_REQUIRE_FOXGLOVE_CLIENT=1, so there the test cannot skip.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <nlohmann/json.hpp>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include "core/mesh/ply.h"
#include "tests/integration/integration_support.h"

namespace edgecarve::testing {
namespace {

namespace fs = std::filesystem;
using TriangleKey = std::array<float, 9>;

constexpr int kFrames = 160;
const char* const kPackages[] = {"@foxglove/ws-protocol", "@foxglove/schemas", "ws", "protobufjs"};

fs::path NodeModules() {
  if (const char* env = std::getenv("EDGECARVE_FOXGLOVE_NODE_MODULES"); env && *env) return env;
  return fs::path(EDGECARVE_FOXGLOVE_NODE_DIR) / "node_modules";
}

// Empty when node and the packages are there, else what is missing.
std::string MissingClient() {
  if (!fs::exists("/usr/bin/node")) return "/usr/bin/node (apt-get install nodejs)";
  std::string missing;
  for (const char* package : kPackages) {
    if (!fs::exists(NodeModules() / package / "package.json"))
      missing += std::string(" ") + package;
  }
  return missing.empty() ? "" : "npm packages" + missing + " in " + NodeModules().string();
}

std::multiset<TriangleKey> PlyTriangles(const std::string& bytes) {
  std::istringstream in(bytes);
  const TriangleMesh mesh = ReadPly(in, "edgecarvectl mesh");
  std::multiset<TriangleKey> out;
  for (const auto& t : mesh.triangles) {
    TriangleKey key{};
    for (int k = 0; k < 3; ++k) {
      for (int c = 0; c < 3; ++c) key[3 * k + c] = static_cast<float>(mesh.vertices[t[k]][c]);
    }
    out.insert(key);
  }
  return out;
}

std::multiset<TriangleKey> ViewerTriangles(const fs::path& file) {
  std::ifstream in(file);
  std::multiset<TriangleKey> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::istringstream words(line);
    TriangleKey key{};
    for (float& x : key) {
      double value = 0;
      words >> value;
      x = static_cast<float>(value);  // the viewer prints the float32 values exactly
    }
    out.insert(key);
  }
  return out;
}

// VmHWM (peak resident set) of a process, in kB; -1 when unreadable.
long PeakRssKb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::strtol(line.c_str() + 6, nullptr, 10);
  }
  return -1;
}

// A TCP client that speaks just enough WebSocket to misbehave: a handshake
// with the Foxglove subprotocol, masked text frames, and nothing else.
class RawWsClient {
 public:
  RawWsClient(int port, int receive_buffer) {
    fd_ = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (receive_buffer > 0) {
      setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer, sizeof receive_buffer);
    }
    timeval timeout{5, 0};
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(static_cast<std::uint16_t>(port));
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = connect(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0;
  }
  ~RawWsClient() {
    if (fd_ >= 0) close(fd_);
  }
  bool Connected() const { return connected_; }
  bool SendRaw(const std::string& bytes) {
    return send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL) ==
           static_cast<ssize_t>(bytes.size());
  }
  // Sends the upgrade request and reads the 101 response head.
  bool Handshake() {
    SendRaw(
        "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
        "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n"
        "Sec-WebSocket-Protocol: foxglove.websocket.v1\r\n\r\n");
    std::string head;
    char c = 0;
    while (head.find("\r\n\r\n") == std::string::npos && recv(fd_, &c, 1, 0) == 1) head += c;
    return head.rfind("HTTP/1.1 101", 0) == 0;
  }
  bool SendText(const std::string& text) {
    std::string frame;
    frame += static_cast<char>(0x81);
    if (text.size() < 126) {
      frame += static_cast<char>(0x80 | text.size());
    } else {
      frame += static_cast<char>(0x80 | 126);
      frame += static_cast<char>((text.size() >> 8) & 0xff);
      frame += static_cast<char>(text.size() & 0xff);
    }
    const char mask[4] = {0x11, 0x22, 0x33, 0x44};
    frame.append(mask, 4);
    for (std::size_t i = 0; i < text.size(); ++i) frame += static_cast<char>(text[i] ^ mask[i % 4]);
    return SendRaw(frame);
  }
  // Reads (and discards) until the server ends the connection; false when it
  // is still open after `seconds`.
  bool DrainUntilEof(int seconds) {
    const TimestampNs deadline = MonotonicNowNs() + SecondsToNanos(seconds);
    char buffer[65536];
    while (MonotonicNowNs() < deadline) {
      const ssize_t n = recv(fd_, buffer, sizeof buffer, 0);
      if (n == 0) return true;
      if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) return true;
    }
    return false;
  }
  // True when the server closes the connection (a close frame or EOF) within
  // the timeout. Only for connections that carry text frames before it.
  bool ClosedByServer() {
    char buffer[4096];
    for (int i = 0; i < 100; ++i) {
      const ssize_t n = recv(fd_, buffer, sizeof buffer, 0);
      if (n == 0) return true;
      if (n < 0) return false;  // timeout
      for (ssize_t k = 0; k + 1 < n; ++k) {
        if (static_cast<unsigned char>(buffer[k]) == 0x88) return true;  // close frame
      }
    }
    return false;
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
};

class FoxgloveTest : public GeneratedDriveTest<kFrames> {
 protected:
  void SetUp() override {
    GeneratedDriveTest<kFrames>::SetUp();
    if (IsSkipped()) return;
    const std::string missing = MissingClient();
    if (!missing.empty()) {
      const std::string how = "missing " + missing + "; install with: npm install --prefix " +
                              std::string(EDGECARVE_FOXGLOVE_NODE_DIR) +
                              " @foxglove/ws-protocol @foxglove/schemas ws protobufjs";
      if (std::getenv("EDGECARVE_REQUIRE_FOXGLOVE_CLIENT") != nullptr) FAIL() << how;
      GTEST_SKIP() << how;
    }
    // Retirement close behind the car, so the 160 m drive has frozen chunks,
    // and a replay at 4x its recorded pace, so viewers watch the map grow.
    std::ofstream(ConfigPath()) << "carving:\n  retire_distance_m: 75\n"
                                   "snapshots:\n  view_period_s: 0.2\n"
                                   "sources:\n  replay:\n    time_scale: 4\n";
  }

  std::unique_ptr<ChildProcess> StartDaemon() {
    std::vector<std::string> args = DaemonArgs("realtime");
    args.insert(args.end(), {"--config", ConfigPath().string()});
    auto daemon =
        std::make_unique<ChildProcess>(args, std::vector<std::string>{}, dir_ / "daemon.log");
    EXPECT_TRUE(WaitForSocket(Socket(), 20 * kNanosPerSecond)) << daemon->Log();
    return daemon;
  }

  // edgecarve-foxglove on a free port; *port is read from its first line.
  std::unique_ptr<ChildProcess> StartBridge(const std::vector<std::string>& extra, int* port) {
    std::vector<std::string> args = {BuiltProgram("edgecarve-foxglove").string(),
                                     "--socket",
                                     Socket(),
                                     "--port",
                                     "0",
                                     "--poll-period",
                                     "0.1"};
    args.insert(args.end(), extra.begin(), extra.end());
    auto bridge =
        std::make_unique<ChildProcess>(args, std::vector<std::string>{}, dir_ / "bridge.log");
    const std::regex serving(R"(serving ws://127\.0\.0\.1:([0-9]+))");
    *port = 0;
    for (int i = 0; i < 200 && *port == 0; ++i) {
      std::smatch match;
      const std::string log = bridge->Log();
      if (std::regex_search(log, match, serving)) *port = std::stoi(match[1]);
      if (*port == 0) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    EXPECT_GT(*port, 0) << bridge->Log();
    return bridge;
  }

  std::unique_ptr<ChildProcess> StartViewers(int port, int count) {
    fs::create_directories(dir_ / "viewer");
    return std::make_unique<ChildProcess>(
        std::vector<std::string>{
            "/usr/bin/node",
            std::string(EDGECARVE_SOURCE_DIR) + "/tests/integration/foxglove/viewer.js",
            "ws://127.0.0.1:" + std::to_string(port), (dir_ / "viewer").string(),
            std::to_string(count)},
        std::vector<std::string>{"NODE_PATH=" + NodeModules().string()}, dir_ / "viewer.log");
  }

  // Waits for the replay to end; returns the final STATS.
  nlohmann::json WaitFinished() {
    nlohmann::json status;
    for (int i = 0; i < 600; ++i) {
      std::string out;
      RunCtl(Socket(), "status", &out);
      status = nlohmann::json::parse(out, nullptr, false);
      if (!status.is_discarded() && status.value("state", "") == "finished") break;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    EXPECT_EQ(status.value("state", ""), "finished");
    std::string out;
    RunCtl(Socket(), "stats", &out);
    return nlohmann::json::parse(out, nullptr, false);
  }

  // The daemon's map now (the version it is at), as triangles; tells the
  // viewers how many to expect and waits for them to write what they built.
  std::multiset<TriangleKey> FinalMapToViewers(ChildProcess* viewers, std::uint64_t* version) {
    std::string header;
    EXPECT_EQ(RunCtl(Socket(), "mesh -o '" + (dir_ / "map.ply").string() + "' 2>&1", &header), 0);
    *version = nlohmann::json::parse(header, nullptr, false).value("version", std::uint64_t{0});
    std::multiset<TriangleKey> expected = PlyTriangles(ReadFile(dir_ / "map.ply"));
    std::ofstream(dir_ / "viewer" / "expect.tmp") << "{\"triangles\":" << expected.size() << "}";
    fs::rename(dir_ / "viewer" / "expect.tmp", dir_ / "viewer" / "expect.json");
    const std::optional<int> rc = viewers->Wait(60 * kNanosPerSecond);
    EXPECT_TRUE(rc.has_value()) << viewers->Log();
    EXPECT_EQ(rc.value_or(-1), 0) << viewers->Log() << ReadFile(dir_ / "viewer" / "summary.json");
    return expected;
  }

  nlohmann::json Summary() {
    return nlohmann::json::parse(ReadFile(dir_ / "viewer" / "summary.json"), nullptr, false);
  }
};

TEST_F(FoxgloveTest, OfficialClientRebuildsTheDaemonsMap) {
  auto daemon = StartDaemon();
  int port = 0;
  auto bridge = StartBridge({}, &port);
  ASSERT_GT(port, 0);
  auto viewer = StartViewers(port, 1);
  const nlohmann::json stats = WaitFinished();
  std::uint64_t version = 0;
  const std::multiset<TriangleKey> expected = FinalMapToViewers(viewer.get(), &version);
  const nlohmann::json summary = Summary();
  ASSERT_TRUE(summary.is_object()) << viewer->Log();

  // The same triangles, exactly (float32 both ways), frozen chunks and live part.
  const std::multiset<TriangleKey> rebuilt = ViewerTriangles(dir_ / "viewer" / "triangles.txt");
  EXPECT_GT(expected.size(), 1000U);
  EXPECT_EQ(rebuilt.size(), expected.size());
  EXPECT_TRUE(rebuilt == expected) << "the viewer's mesh differs from edgecarvectl mesh";
  EXPECT_GE(summary["frozen_entities"].get<int>(), 3) << "the drive must retire surface";
  EXPECT_TRUE(summary["duplicates"].empty()) << summary["duplicates"];
  EXPECT_EQ(summary["delete_all"], 1);
  EXPECT_TRUE(summary["versions_increase"].get<bool>());
  EXPECT_LE(summary["max_version"].get<std::uint64_t>(), version);
  // Incremental: several mesh messages while the map grew, never the whole map each time.
  EXPECT_GE(summary["counts"]["/edgecarve/mesh"].get<int>(), 3);

  const std::vector<std::string> topics = {"/edgecarve/image",
                                           "/edgecarve/log",
                                           "/edgecarve/mesh",
                                           "/edgecarve/stats",
                                           "/edgecarve/status",
                                           "/edgecarve/trajectory",
                                           "/tf"};
  EXPECT_EQ(summary["topics"].get<std::vector<std::string>>(), topics);
  for (const char* topic :
       {"/edgecarve/mesh", "/tf", "/edgecarve/trajectory", "/edgecarve/log", "/edgecarve/image"}) {
    EXPECT_TRUE(summary["advertised_checked"].value(topic, false)) << topic;
  }
  EXPECT_GT(summary["transforms"].get<int>(), 3);
  EXPECT_EQ(summary["last_transform"]["parent_frame_id"], "world");
  EXPECT_EQ(summary["last_transform"]["child_frame_id"], "camera");
  EXPECT_GT(summary["poses"].get<int>(), 3);
  EXPECT_TRUE(summary["stats_has_bridge"].get<bool>());
  // The camera image at 2 Hz of the 4 s replay: a JPEG in the camera frame.
  EXPECT_GE(summary["images"].get<int>(), 2);
  EXPECT_EQ(summary["image_format"], "jpeg");
  EXPECT_TRUE(summary["image_is_jpeg"].get<bool>());
  EXPECT_EQ(summary["image_frame"], "camera");
  bool saw_finished_log = false;
  for (const auto& line : summary["logs"]) {
    saw_finished_log |= line.get<std::string>().find("-> finished") != std::string::npos;
  }
  EXPECT_TRUE(saw_finished_log) << summary["logs"];
  EXPECT_GT(stats["frames"]["processed"].get<int>(), kFrames / 2);
  std::printf(
      "foxglove: %zu triangles rebuilt in %d frozen entities + live, %d mesh messages, "
      "%d transforms, %d poses\n",
      rebuilt.size(), summary["frozen_entities"].get<int>(),
      summary["counts"]["/edgecarve/mesh"].get<int>(), summary["transforms"].get<int>(),
      summary["poses"].get<int>());

  bridge->Signal(SIGTERM);
  EXPECT_EQ(bridge->Wait(10 * kNanosPerSecond).value_or(-1), 0) << bridge->Log();
  daemon->Signal(SIGTERM);
  EXPECT_EQ(daemon->Wait(20 * kNanosPerSecond).value_or(-1), 0);
}

TEST_F(FoxgloveTest, HostileViewersDoNotHurtTheBridgeOrOthers) {
  auto daemon = StartDaemon();
  int port = 0;
  // Small bounds, so that the viewer that never reads hits them quickly.
  auto bridge = StartBridge({"--max-queue-bytes", "262144", "--changes-max-bytes", "65536",
                             "--socket-send-buffer", "65536", "--stall-disconnect", "8"},
                            &port);
  ASSERT_GT(port, 0);

  // A subscriber to every channel that never reads (tiny receive buffer).
  RawWsClient sleeper(port, 4096);
  ASSERT_TRUE(sleeper.Connected());
  ASSERT_TRUE(sleeper.Handshake());
  // Every channel, and the mesh three times over (three cursors), so that it
  // is offered more than its socket holds even when the daemon maps slowly.
  std::string subscribe = R"({"op":"subscribe","subscriptions":[{"id":11,"channelId":1},)"
                          R"({"id":21,"channelId":1})";
  for (int c = 1; c <= 7; ++c) {
    subscribe += ",{\"id\":" + std::to_string(c) + ",\"channelId\":" + std::to_string(c) + "}";
  }
  ASSERT_TRUE(sleeper.SendText(subscribe + "]}"));

  // Garbage: not HTTP at all; a handshake then text that is not JSON; then
  // a well-formed message of the wrong shape.
  {
    RawWsClient noise(port, 0);
    ASSERT_TRUE(noise.Connected());
    noise.SendRaw(std::string("\x16\x03\x01\x02\x00\x01\x00\x01\xfc\x03\x03", 11) +
                  std::string(300, '\xee') + "\r\n\r\n");
    EXPECT_TRUE(noise.ClosedByServer());
  }
  for (const std::string& bad :
       {std::string("{{{ not json"),
        std::string(R"({"op":"subscribe","subscriptions":[{"id":-4}]})")}) {
    RawWsClient rude(port, 0);
    ASSERT_TRUE(rude.Handshake());
    ASSERT_TRUE(rude.SendText(bad));
    EXPECT_TRUE(rude.ClosedByServer()) << bad;
  }

  auto viewers = StartViewers(port, 16);
  const nlohmann::json stats = WaitFinished();
  std::uint64_t version = 0;
  const std::multiset<TriangleKey> expected = FinalMapToViewers(viewers.get(), &version);
  const nlohmann::json summary = Summary();
  ASSERT_TRUE(summary.is_object()) << viewers->Log();
  ASSERT_EQ(summary["viewers"].size(), 16U);
  for (const auto& each : summary["viewers"]) {
    EXPECT_EQ(each["triangles"].get<std::size_t>(), expected.size());
    EXPECT_EQ(each["duplicates"], 0);
    EXPECT_TRUE(each["errors"].empty()) << each["errors"];
  }
  EXPECT_TRUE(ViewerTriangles(dir_ / "viewer" / "triangles.txt") == expected);

  ASSERT_TRUE(bridge->Running()) << bridge->Log();
  // The viewer that never reads is disconnected once its queue has not
  // drained for 8 s (the bridge keeps offering it its missing parts).
  bool stalled = false;
  for (int i = 0; i < 600 && !stalled; ++i) {
    stalled = bridge->Log().find("disconnecting a viewer that does not read") != std::string::npos;
    if (!stalled) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_TRUE(stalled) << bridge->Log();
  EXPECT_TRUE(sleeper.DrainUntilEof(20));
  const long peak_kb = PeakRssKb(bridge->Pid());
  bridge->Signal(SIGTERM);
  EXPECT_EQ(bridge->Wait(10 * kNanosPerSecond).value_or(-1), 0) << bridge->Log();
  // The bridge's own totals, printed when it stops.
  const std::regex totals(
      R"(stopped: ([0-9]+) viewer\(s\) served, ([0-9]+) messages, ([0-9]+) bytes sent, ([0-9]+) )"
      R"(dropped, ([0-9]+) stall disconnects, ([0-9]+) protocol errors)");
  std::smatch match;
  const std::string log = bridge->Log();
  ASSERT_TRUE(std::regex_search(log, match, totals)) << log;
  const long dropped = std::stol(match[4]), stalls = std::stol(match[5]),
             errors = std::stol(match[6]);
  EXPECT_GE(errors, 2);
  EXPECT_GT(dropped, 0) << "the viewer that never reads was never over its bound";
  EXPECT_EQ(stalls, 1) << "only the viewer that never reads is disconnected";
  // 19 connections with queue bounds of 256 kB each, plus the encoding of
  // 64 kB parts: far below this; without the bounds the sleeper alone would
  // hold every message sent to it.
  EXPECT_GT(peak_kb, 0);
  EXPECT_LT(peak_kb, 100 * 1024) << "bridge peak RSS " << peak_kb << " kB";
  // Measured, not asserted beyond progress (no timed tests): the daemon's
  // frames with these viewers, docs/FOXGLOVE.md compares it to a run without.
  EXPECT_GT(stats["frames"]["processed"].get<int>(), kFrames / 2);
  std::printf(
      "foxglove hostile: bridge peak RSS %ld kB, %ld dropped, %ld stall disconnects, "
      "%ld protocol errors, %s bytes sent; daemon processed %s, dropped stale %s\n",
      peak_kb, dropped, stalls, errors, match[3].str().c_str(),
      stats["frames"]["processed"].dump().c_str(),
      stats["frames"].value("dropped_stale", nlohmann::json()).dump().c_str());
  daemon->Signal(SIGTERM);
  EXPECT_EQ(daemon->Wait(20 * kNanosPerSecond).value_or(-1), 0);
}

}  // namespace
}  // namespace edgecarve::testing
