#include "daemon/server.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <fstream>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "core/common/error.h"
#include "core/mesh/mesh_topology.h"
#include "core/mesh/ply.h"
#include "tests/common/test_meshes.h"
#include "tests/common/test_support.h"
#include "tools/ctl/changes_reply.h"
#include "tools/ctl/query_client.h"

namespace edgecarve {
namespace {

using testing::Tetrahedron;

constexpr DurationNs kTimeout = 5 * kNanosPerSecond;

// A fixed map of two tetrahedra, 50 m apart.
class FakeQuery : public MapQuery {
 public:
  FakeQuery() {
    auto view = std::make_shared<MapView>();
    TriangleMesh both = Tetrahedron({0, 0, 0});
    TriangleMesh far = Tetrahedron({50, 0, 0});
    for (auto& t : far.triangles) {
      both.triangles.push_back({t[0] + 4, t[1] + 4, t[2] + 4});
    }
    both.vertices.insert(both.vertices.end(), far.vertices.begin(), far.vertices.end());
    view->live = std::make_shared<const TriangleMesh>(both);
    view->frames = 3;
    view->version = 9;
    view_ = view;
  }
  nlohmann::json Status() const override { return {{"class", "STATUS"}, {"state", "running"}}; }
  nlohmann::json Stats() const override { return {{"class", "STATS"}, {"frames", 3}}; }
  std::shared_ptr<const MapView> View() const override {
    std::lock_guard<std::mutex> lock(mutex_);
    return view_;
  }
  // Replaces the view while the server runs.
  void SetView(std::shared_ptr<const MapView> view) {
    std::lock_guard<std::mutex> lock(mutex_);
    view_ = std::move(view);
  }
  std::uint64_t SnapshotSequence() const override { return 4; }
  void RequestSnapshot() override { ++snapshot_requests; }
  void SetLive(const TriangleMesh& mesh) {
    auto view = std::make_shared<MapView>(*view_);
    view->live = std::make_shared<const TriangleMesh>(mesh);
    view_ = view;
  }

  void SetRetired(std::vector<std::shared_ptr<const RetiredChunk>> retired) {
    auto view = std::make_shared<MapView>(*view_);
    view->retired = std::move(retired);
    view_ = view;
  }

  int snapshot_requests = 0;

 private:
  mutable std::mutex mutex_;
  std::shared_ptr<const MapView> view_;
};

class ServerTest : public ::testing::Test {
 protected:
  void StartServer(ServerOptions options = {}) {
    options.socket_path = (dir_ / "q.sock").string();
    server_ = std::make_unique<Server>(options, &query_);
    server_->Open();
    server_->Start();
  }
  std::string Path() const { return (dir_ / "q.sock").string(); }

  nlohmann::json Ask(QueryClient& client, const std::string& request) {
    client.Send(request);
    const auto line = client.ReadLine(kTimeout);
    EXPECT_TRUE(line.has_value()) << request;
    return line ? nlohmann::json::parse(*line) : nlohmann::json();
  }

  testing::TempDir dir_;
  FakeQuery query_;
  std::unique_ptr<Server> server_;
};

// Raw socket helpers, independent of QueryClient.
int RawConnect(const std::string& path) {
  const int fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::snprintf(address.sun_path, sizeof address.sun_path, "%s", path.c_str());
  if (connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) {
    close(fd);
    return -1;
  }
  return fd;
}

TEST_F(ServerTest, BannerStatusStatsAndVersion) {
  StartServer();
  QueryClient client;
  client.Connect(Path(), kTimeout);
  const auto banner = nlohmann::json::parse(client.Banner());
  EXPECT_EQ(banner["class"], "VERSION");
  EXPECT_EQ(banner["proto_major"], 1);
  EXPECT_TRUE(banner.contains("proto_minor"));
  EXPECT_TRUE(banner.contains("release"));
  EXPECT_EQ(Ask(client, "?STATUS;")["state"], "running");
  const auto stats = Ask(client, "?STATS;");
  EXPECT_EQ(stats["class"], "STATS");
  EXPECT_EQ(stats["server"]["clients"], 1);
  EXPECT_EQ(Ask(client, "?VERSION;")["class"], "VERSION");
  EXPECT_EQ(Ask(client, "?SNAPSHOT;")["class"], "SNAPSHOT_REQUEST");
  server_->Stop();
  EXPECT_EQ(query_.snapshot_requests, 1);
}

TEST_F(ServerTest, SocketIsMode0660AndPathRulesHold) {
  StartServer();
  struct stat info {};
  ASSERT_EQ(stat(Path().c_str(), &info), 0);
  EXPECT_TRUE(S_ISSOCK(info.st_mode));
  EXPECT_EQ(info.st_mode & 0777, 0660U);
  // A second daemon on the same live socket is refused.
  ServerOptions options;
  options.socket_path = Path();
  Server second(options, &query_);
  EXPECT_THROW(second.Open(), InputError);
  // A regular file at the path is never replaced.
  std::ofstream(dir_ / "file.sock") << "data";
  options.socket_path = (dir_ / "file.sock").string();
  Server third(options, &query_);
  EXPECT_THROW(third.Open(), InputError);
  std::ifstream kept(dir_ / "file.sock");
  std::string text;
  kept >> text;
  EXPECT_EQ(text, "data");
  // A stale socket (nobody listening) is replaced.
  server_.reset();
  const int stale = socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::snprintf(address.sun_path, sizeof address.sun_path, "%s", Path().c_str());
  ASSERT_EQ(bind(stale, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
  close(stale);
  StartServer();
  QueryClient client;
  EXPECT_NO_THROW(client.Connect(Path(), kTimeout));
}

TEST_F(ServerTest, UnknownGroupIsAnError) {
  ServerOptions options;
  options.socket_path = Path();
  options.socket_group = "no-such-group-edgecarve";
  Server server(options, &query_);
  EXPECT_THROW(server.Open(), InputError);
}

TEST_F(ServerTest, MalformedRequestsGetErrorsAndTheConnectionStaysUsable) {
  StartServer();
  QueryClient client;
  client.Connect(Path(), kTimeout);
  for (const std::string bad :
       {"?BOGUS;", "STATUS", "?status;", "?MESH={not json};",
        "?MESH={\"radius\":-1,\"center\":[0,0,0]};", "?MESH={\"center\":[0,0],\"radius\":1};",
        "?WATCH={\"enable\":3};", "?MESH=[1];", "\xff\xfe?;", "?MESH={\"colour\":1};"}) {
    const auto reply = Ask(client, bad);
    EXPECT_EQ(reply["class"], "ERROR") << bad;
    EXPECT_FALSE(reply["message"].get<std::string>().empty());
  }
  EXPECT_EQ(Ask(client, "?STATUS;")["class"], "STATUS");
}

TEST_F(ServerTest, OverLongRequestIsRejectedAndSkipped) {
  ServerOptions options;
  options.max_request_bytes = 128;
  StartServer(options);
  QueryClient client;
  client.Connect(Path(), kTimeout);
  const auto reply = Ask(client, "?STATUS;" + std::string(5000, 'x'));
  EXPECT_EQ(reply["class"], "ERROR");
  EXPECT_NE(reply["message"].get<std::string>().find("longer than 128"), std::string::npos);
  EXPECT_EQ(Ask(client, "?STATUS;")["class"], "STATUS");  // nothing of the long line leaks
}

TEST_F(ServerTest, MeshReplyCarriesAParsableManifoldPly) {
  StartServer();
  QueryClient client;
  client.Connect(Path(), kTimeout);
  const auto header = Ask(client, "?MESH;");
  ASSERT_EQ(header["class"], "MESH");
  const std::string bytes = client.ReadBytes(header["bytes"].get<std::size_t>(), kTimeout);
  std::istringstream in(bytes);
  PlyMetadata metadata;
  const TriangleMesh mesh = ReadPly(in, "reply", &metadata);
  EXPECT_EQ(mesh.triangles.size(), 8U);
  EXPECT_TRUE(AnalyzeTopology(mesh).IsOrientedManifold());
  EXPECT_EQ(metadata.sequence, 4U);
  // The part within 5 m of the far tetrahedron only.
  const auto part = Ask(client, "?MESH={\"center\":[50,0,0],\"radius\":5};");
  ASSERT_EQ(part["class"], "MESH");
  EXPECT_TRUE(part["cropped"].get<bool>());
  const std::string part_bytes = client.ReadBytes(part["bytes"].get<std::size_t>(), kTimeout);
  std::istringstream part_in(part_bytes);
  EXPECT_EQ(ReadPly(part_in, "part").triangles.size(), 4U);
  EXPECT_EQ(Ask(client, "?STATUS;")["class"], "STATUS");  // framing intact after binary
}

TEST_F(ServerTest, TheWholeMapIsStreamedWhateverItsSizeAPartMustFitTheCap) {
  TriangleMesh big;
  for (int i = 0; i < 200; ++i) {
    const TriangleMesh t = Tetrahedron({10.0 * i, 0, 0});
    const auto base = static_cast<std::uint32_t>(big.vertices.size());
    big.vertices.insert(big.vertices.end(), t.vertices.begin(), t.vertices.end());
    for (const auto& f : t.triangles)
      big.triangles.push_back({f[0] + base, f[1] + base, f[2] + base});
  }
  query_.SetLive(big);
  ServerOptions options;
  options.max_mesh_bytes = 4096;
  options.max_output_bytes = 4096 + 65536;
  StartServer(options);
  QueryClient client;
  client.Connect(Path(), kTimeout);
  // The whole map is streamed, larger than max_mesh_bytes or not.
  const auto whole = Ask(client, "?MESH;");
  ASSERT_EQ(whole["class"], "MESH");
  EXPECT_GT(whole["bytes"].get<std::size_t>(), 4096U);
  const std::string all = client.ReadBytes(whole["bytes"].get<std::size_t>(), kTimeout);
  std::istringstream whole_in(all);
  EXPECT_EQ(ReadPly(whole_in, "whole").triangles.size(), 800U);
  // A part is built at once and must fit.
  const auto refused = Ask(client, "?MESH={\"center\":[1000,0,0],\"radius\":1000};");
  EXPECT_EQ(refused["class"], "ERROR");
  EXPECT_NE(refused["message"].get<std::string>().find("max_mesh_bytes"), std::string::npos);
  const auto part = Ask(client, "?MESH={\"center\":[100,0,0],\"radius\":12};");
  ASSERT_EQ(part["class"], "MESH");
  const std::string bytes = client.ReadBytes(part["bytes"].get<std::size_t>(), kTimeout);
  std::istringstream in(bytes);
  EXPECT_EQ(ReadPly(in, "part").triangles.size(), 12U);  // tetrahedra at 90, 100 and 110 m
}

TriangleMesh Tetrahedra(int n, double x0) {
  TriangleMesh mesh;
  for (int i = 0; i < n; ++i) {
    const TriangleMesh t = Tetrahedron({x0 + 3.0 * i, 0, 0});
    const auto base = static_cast<std::uint32_t>(mesh.vertices.size());
    mesh.vertices.insert(mesh.vertices.end(), t.vertices.begin(), t.vertices.end());
    for (const auto& f : t.triangles)
      mesh.triangles.push_back({f[0] + base, f[1] + base, f[2] + base});
  }
  return mesh;
}

// A whole-map reply larger than the socket buffers goes out block by block
// (daemon/map_ply.h MapPlyStream): the bytes equal the one-piece encoding,
// WATCH events that arrive meanwhile follow the reply instead of landing
// inside it, and the next request is answered after it.
TEST_F(ServerTest, LargeMeshReplyIsStreamedIntactWithEventsAfterIt) {
  std::vector<std::shared_ptr<const RetiredChunk>> retired;
  for (int c = 0; c < 3; ++c) {
    auto chunk = std::make_shared<RetiredChunk>();
    chunk->mesh = std::make_shared<const TriangleMesh>(Tetrahedra(2000, -100000.0 * (c + 1)));
    chunk->vertices = chunk->mesh->vertices.size();
    chunk->triangles = chunk->mesh->triangles.size();
    retired.push_back(chunk);
  }
  query_.SetRetired(retired);
  query_.SetLive(Tetrahedra(30000, 0.0));  // 120 k triangles, about 3 MB with the chunks
  StartServer();
  const std::shared_ptr<const MapView> view = query_.View();
  const auto expected = EncodeMapPly(*view, MapMetadata(*view, 4), std::nullopt, 1 << 30);
  ASSERT_TRUE(expected.has_value());
  QueryClient client;
  client.Connect(Path(), kTimeout);
  EXPECT_EQ(Ask(client, "?WATCH={\"enable\":true};")["class"], "WATCH");
  const auto header = Ask(client, "?MESH;");
  ASSERT_EQ(header["class"], "MESH");
  ASSERT_EQ(header["bytes"].get<std::size_t>(), expected->size());
  server_->Broadcast({{"class", "SNAPSHOT"}, {"sequence", 1}});  // while the reply is under way
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const std::string bytes = client.ReadBytes(expected->size(), kTimeout);
  EXPECT_TRUE(bytes == *expected) << "streamed bytes differ from the one-piece encoding";
  std::istringstream in(bytes);
  const TriangleMesh mesh = ReadPly(in, "streamed");
  EXPECT_EQ(mesh.triangles.size(), 4U * (30000 + 3 * 2000));
  EXPECT_TRUE(AnalyzeTopology(mesh).IsOrientedManifold());
  const auto event = client.ReadLine(kTimeout);
  ASSERT_TRUE(event.has_value());
  EXPECT_EQ(nlohmann::json::parse(*event)["sequence"], 1);
  EXPECT_EQ(Ask(client, "?STATUS;")["class"], "STATUS");
}

TEST_F(ServerTest, WatchPushesEventsOnlyToWatchers) {
  StartServer();
  QueryClient watcher, other;
  watcher.Connect(Path(), kTimeout);
  other.Connect(Path(), kTimeout);
  const auto ack = Ask(watcher, "?WATCH={\"enable\":true};");
  EXPECT_EQ(ack["class"], "WATCH");
  EXPECT_TRUE(ack["enable"].get<bool>());
  server_->Broadcast({{"class", "SNAPSHOT"}, {"sequence", 1}});
  server_->Broadcast({{"class", "SNAPSHOT"}, {"sequence", 2}});
  for (int expected = 1; expected <= 2; ++expected) {
    const auto line = watcher.ReadLine(kTimeout);
    ASSERT_TRUE(line.has_value());
    EXPECT_EQ(nlohmann::json::parse(*line)["sequence"], expected);
  }
  EXPECT_FALSE(other.ReadLine(200 * kNanosPerMilli).has_value());
  EXPECT_FALSE(Ask(watcher, "?WATCH={\"enable\":false};")["enable"].get<bool>());
  server_->Broadcast({{"class", "SNAPSHOT"}, {"sequence", 3}});
  EXPECT_FALSE(watcher.ReadLine(200 * kNanosPerMilli).has_value());
}

TEST_F(ServerTest, ServesAtLeast64ClientsAndRefusesOneMore) {
  StartServer();
  std::vector<std::unique_ptr<QueryClient>> clients;
  for (int i = 0; i < 64; ++i) {
    clients.push_back(std::make_unique<QueryClient>());
    clients.back()->Connect(Path(), kTimeout);
  }
  const int extra = RawConnect(Path());
  ASSERT_GE(extra, 0);
  char buffer[512] = {};
  const ssize_t n = recv(extra, buffer, sizeof buffer - 1, 0);
  close(extra);
  ASSERT_GT(n, 0);
  EXPECT_NE(std::string(buffer).find("too many clients"), std::string::npos);
  for (auto& c : clients) EXPECT_EQ(Ask(*c, "?STATUS;")["class"], "STATUS");
  EXPECT_EQ(server_->Counters().refused_full.load(), 1U);
  clients.clear();
}

TEST_F(ServerTest, AClientThatStopsReadingDoesNotStallOthers) {
  ServerOptions options;
  options.max_mesh_bytes = 1024;
  options.max_output_bytes = 1024 + 65536;
  StartServer(options);
  // The stuck client asks for a lot and never reads.
  const int stuck = RawConnect(Path());
  ASSERT_GE(stuck, 0);
  int small = 4096;
  setsockopt(stuck, SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
  std::string flood = "?WATCH={\"enable\":true};\n";
  for (int i = 0; i < 2000; ++i) flood += "?MESH;\n";
  [[maybe_unused]] ssize_t sent = send(stuck, flood.data(), flood.size(), MSG_DONTWAIT);
  // Others are still served promptly while events pile up for the stuck one.
  QueryClient client;
  client.Connect(Path(), kTimeout);
  for (int i = 0; i < 200; ++i) {
    server_->Broadcast({{"class", "SNAPSHOT"}, {"sequence", i}, {"pad", std::string(2000, 'p')}});
  }
  const TimestampNs start = MonotonicNowNs();
  EXPECT_EQ(Ask(client, "?STATUS;")["class"], "STATUS");
  EXPECT_LT(MonotonicNowNs() - start, kNanosPerSecond);
  // The stuck watcher was disconnected once its queued output hit the cap.
  for (int i = 0; i < 100 && server_->Counters().slow_disconnects.load() == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(server_->Counters().slow_disconnects.load(), 1U);
  close(stuck);
}

TEST_F(ServerTest, ClientsDisconnectingMidReplyAreHarmless) {
  StartServer();
  for (int i = 0; i < 50; ++i) {
    const int fd = RawConnect(Path());
    ASSERT_GE(fd, 0);
    const std::string request = "?MESH;\n?STATS;\n";
    [[maybe_unused]] ssize_t n = send(fd, request.data(), request.size(), 0);
    close(fd);
  }
  QueryClient client;
  client.Connect(Path(), kTimeout);
  EXPECT_EQ(Ask(client, "?STATUS;")["class"], "STATUS");
}

using TriangleKey = std::array<std::array<float, 3>, 3>;

// A mesh's triangles as vertex-coordinate triples (float32, as both the PLY
// and the CHANGES payload carry them).
void AddTriangles(const ChangedMesh& mesh, std::multiset<TriangleKey>* out) {
  for (const auto& t : mesh.triangles) {
    out->insert({mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]});
  }
}

std::multiset<TriangleKey> TrianglesOf(const TriangleMesh& mesh) {
  std::multiset<TriangleKey> out;
  auto f = [](const Eigen::Vector3d& v) {
    return std::array<float, 3>{static_cast<float>(v.x()), static_cast<float>(v.y()),
                                static_cast<float>(v.z())};
  };
  for (const auto& t : mesh.triangles) {
    out.insert({f(mesh.vertices[t[0]]), f(mesh.vertices[t[1]]), f(mesh.vertices[t[2]])});
  }
  return out;
}

std::shared_ptr<RetiredChunk> MemoryChunk(std::uint64_t index, std::uint64_t first_version,
                                          const TriangleMesh& mesh) {
  auto chunk = std::make_shared<RetiredChunk>();
  chunk->index = index;
  chunk->run = 2;
  chunk->first_version = first_version;
  chunk->mesh = std::make_shared<const TriangleMesh>(mesh);
  chunk->vertices = mesh.vertices.size();
  chunk->triangles = mesh.triangles.size();
  return chunk;
}

CameraPose PoseAt(std::uint64_t version, double x) {
  CameraPose pose;
  pose.version = version;
  pose.time_ns = static_cast<TimestampNs>(version) * 100 * kNanosPerMilli;
  pose.position_in_world = {x, 1.0, 2.0};
  return pose;
}

// Version 5 of a map: chunk 1 (first in view 2), chunk 2 as two tile pieces
// on disk (first in view 4), chunk 3 (view 5), a live part changed at 5,
// and one trajectory pose per version.
std::shared_ptr<MapView> ChangesView(const std::filesystem::path& dir) {
  auto view = std::make_shared<MapView>();
  view->version = 5;
  view->live_version = 5;
  view->frames = 12;
  view->live = std::make_shared<const TriangleMesh>(Tetrahedra(2, 0.0));
  view->retired.push_back(MemoryChunk(1, 2, Tetrahedra(3, 100.0)));
  for (int piece = 0; piece < 2; ++piece) {
    const TriangleMesh mesh = Tetrahedra(2, 200.0 + 50 * piece);
    const std::filesystem::path path = dir / ("piece" + std::to_string(piece) + ".ply");
    std::ofstream(path, std::ios::binary) << EncodePly(mesh, {});
    auto entry = std::make_shared<RetiredChunk>();
    entry->index = 2;
    entry->run = 2;
    entry->first_version = 4;
    entry->path = path;
    entry->vertices = mesh.vertices.size();
    entry->triangles = mesh.triangles.size();
    entry->has_tile = true;
    view->retired.push_back(entry);
  }
  view->retired.push_back(MemoryChunk(3, 5, Tetrahedra(1, 300.0)));
  auto block = std::make_shared<std::vector<CameraPose>>();
  for (std::uint64_t v = 1; v <= 5; ++v) block->push_back(PoseAt(v, 10.0 * v));
  view->trajectory.push_back(block);
  view->has_camera = true;
  view->camera = block->back();
  return view;
}

// ?CHANGES from nothing gives the whole map (the same triangles as ?MESH),
// each frozen chunk once under its id, its tile pieces joined; from the
// current version nothing but the pose; from an intermediate version only
// what was added after it.
TEST_F(ServerTest, ChangesGiveWhatWasAddedSinceAVersion) {
  query_.SetView(ChangesView(dir_.path()));
  StartServer();
  QueryClient client;
  client.Connect(Path(), kTimeout);
  EXPECT_EQ(nlohmann::json::parse(client.Banner())["proto_minor"], 1);

  const ChangesReply all = FetchChanges(client, 0, 0, kTimeout);
  EXPECT_TRUE(all.complete);
  EXPECT_EQ(all.version, 5U);
  ASSERT_EQ(all.frozen.size(), 3U);
  EXPECT_EQ(all.frozen[0].id, "r2-c1");
  EXPECT_EQ(all.frozen[1].id, "r2-c2");
  EXPECT_EQ(all.frozen[1].triangles.size(), 16U);  // both pieces
  EXPECT_EQ(all.frozen[2].id, "r2-c3");
  ASSERT_TRUE(all.live.has_value());
  EXPECT_EQ(all.live->triangles.size(), 8U);
  ASSERT_EQ(all.poses.size(), 5U);
  EXPECT_DOUBLE_EQ(all.poses[2].position[0], 30.0);
  ASSERT_TRUE(all.camera.has_value());
  EXPECT_DOUBLE_EQ(all.camera->position[0], 50.0);
  EXPECT_DOUBLE_EQ(all.camera->rotation_xyzw[3], 1.0);

  std::multiset<TriangleKey> rebuilt;
  for (const auto& mesh : all.frozen) AddTriangles(mesh, &rebuilt);
  AddTriangles(*all.live, &rebuilt);
  client.Send("?MESH;");
  const auto header = nlohmann::json::parse(*client.ReadLine(kTimeout));
  std::istringstream in(client.ReadBytes(header["bytes"].get<std::size_t>(), kTimeout));
  EXPECT_EQ(rebuilt, TrianglesOf(ReadPly(in, "mesh")));

  const ChangesReply none = FetchChanges(client, 5, 0, kTimeout);
  EXPECT_TRUE(none.complete);
  EXPECT_TRUE(none.frozen.empty());
  EXPECT_FALSE(none.live.has_value());
  EXPECT_TRUE(none.poses.empty());
  EXPECT_TRUE(none.camera.has_value());
  EXPECT_EQ(none.header["bytes"], 0);

  const ChangesReply since3 = FetchChanges(client, 3, 0, kTimeout);
  ASSERT_EQ(since3.frozen.size(), 2U);
  EXPECT_EQ(since3.frozen[0].id, "r2-c2");
  EXPECT_TRUE(since3.live.has_value());
  EXPECT_EQ(since3.poses.size(), 2U);

  // The live part unchanged since version 5: a later view (6) without new
  // surface sends neither frozen chunks nor the live part.
  auto later = std::make_shared<MapView>(*ChangesView(dir_.path()));
  later->version = 6;
  query_.SetView(later);
  const ChangesReply unchanged = FetchChanges(client, 5, 0, kTimeout);
  EXPECT_TRUE(unchanged.frozen.empty());
  EXPECT_FALSE(unchanged.live.has_value());
  EXPECT_EQ(unchanged.version, 6U);
}

// A byte bound splits the catch-up at version boundaries: every reply but
// the last is incomplete, its version is the cursor of the next request,
// every chunk arrives exactly once and the live part comes with the last.
TEST_F(ServerTest, ChangesAreBoundedAndResumeFromTheirVersion) {
  query_.SetView(ChangesView(dir_.path()));
  StartServer();
  QueryClient client;
  client.Connect(Path(), kTimeout);
  std::uint64_t since = 0;
  std::vector<std::string> ids;
  int replies = 0, live = 0;
  while (true) {
    const ChangesReply part = FetchChanges(client, since, 100, kTimeout);
    ++replies;
    ASSERT_LT(replies, 10);
    for (const auto& mesh : part.frozen) ids.push_back(mesh.id);
    live += part.live.has_value() ? 1 : 0;
    EXPECT_EQ(part.live.has_value(), part.complete);
    since = part.version;
    if (part.complete) break;
  }
  EXPECT_EQ(replies, 3);  // one version's chunk per reply: versions 2, 4, 5
  EXPECT_EQ(ids, (std::vector<std::string>{"r2-c1", "r2-c2", "r2-c3"}));
  EXPECT_EQ(live, 1);
  EXPECT_EQ(since, 5U);
}

TEST_F(ServerTest, ChangesRejectBadParametersAndAnswerARestartFromZero) {
  query_.SetView(ChangesView(dir_.path()));
  StartServer();
  QueryClient client;
  client.Connect(Path(), kTimeout);
  for (const std::string bad :
       {"?CHANGES={\"since\":-1};", "?CHANGES={\"since\":\"x\"};", "?CHANGES={\"max_bytes\":0};",
        "?CHANGES={\"sinse\":1};", "?CHANGES=[];", "?CHANGES={\"since\":1.5};"}) {
    EXPECT_EQ(Ask(client, bad)["class"], "ERROR") << bad;
  }
  // A client that saw version 40 of an earlier daemon gets everything again.
  const ChangesReply reset = FetchChanges(client, 40, 0, kTimeout);
  EXPECT_TRUE(reset.reset);
  EXPECT_EQ(reset.frozen.size(), 3U);
  EXPECT_EQ(Ask(client, "?STATS;")["server"]["changes_replies"], 1);
}

// ?IMAGE: the newest picture as a JPEG of its size, encoded once per
// picture; an error before there is one.
TEST_F(ServerTest, ImageIsTheNewestPictureAsJpeg) {
  StartServer();
  QueryClient client;
  client.Connect(Path(), kTimeout);
  EXPECT_EQ(Ask(client, "?IMAGE;")["class"], "ERROR");
  auto view = ChangesView(dir_.path());
  auto picture = std::make_shared<CameraPicture>();
  picture->time_ns = 77;
  picture->sequence = 5;
  picture->image = GrayImage(64, 48);
  for (std::size_t i = 0; i < picture->image.pixels.size(); ++i) {
    picture->image.pixels[i] = static_cast<std::uint8_t>(90 + i % 16);
  }
  picture->edge_points = {{10.f, 10.f}, {30.5f, 20.f}};
  view->picture = picture;
  query_.SetView(view);
  for (int round = 0; round < 2; ++round) {
    const auto header = Ask(client, "?IMAGE;");
    ASSERT_EQ(header["class"], "IMAGE");
    EXPECT_EQ(header["format"], "jpeg");
    EXPECT_EQ(header["width"], 64);
    EXPECT_EQ(header["edge_points"], 2);
    EXPECT_EQ(header["time_ns"], 77);
    const std::string bytes = client.ReadBytes(header["bytes"].get<std::size_t>(), kTimeout);
    const std::vector<std::uint8_t> data(bytes.begin(), bytes.end());
    const cv::Mat decoded = cv::imdecode(data, cv::IMREAD_COLOR);
    EXPECT_EQ(decoded.cols, 64);
    EXPECT_EQ(decoded.rows, 48);
    // A drawn edge-point: green dominates on its disc, grey elsewhere.
    const cv::Vec3b at = decoded.at<cv::Vec3b>(10, 10);
    EXPECT_GT(at[1], at[0] + 60);
    const cv::Vec3b away = decoded.at<cv::Vec3b>(40, 50);
    EXPECT_LT(std::abs(away[1] - away[0]), 20);
  }
  const auto stats = Ask(client, "?STATS;");
  EXPECT_EQ(stats["server"]["image_replies"], 2);
  EXPECT_EQ(stats["server"]["images_encoded"], 1);
}

}  // namespace
}  // namespace edgecarve
