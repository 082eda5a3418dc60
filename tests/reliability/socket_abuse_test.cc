// Socket abuse against the real edgecarved (Unix socket, bounded loops):
// 10,000 malformed or oversized requests, 64 clients that send requests and
// never read, clients that disconnect in the middle of a mesh reply and
// connection churn, all at once, while a well-formed client keeps querying.
// Asserted: the well-formed client is served throughout, every malformed
// request gets exactly one ERROR, the daemon's RSS stays bounded and the
// core's frame rate does not collapse (generous margin: a loaded 2-core
// machine and the abusers' own CPU use are part of the measurement).
//
// Under AddressSanitizer or ThreadSanitizer (detected at compile time) every
// correctness assertion stays: one ERROR per malformed request, the good
// client served without a failure, all connections released, a clean exit
// (a TSan report makes the daemon exit non-zero). What changes is what a
// sanitizer changes by itself: the drive is replayed at 2 frames/s (150 s
// instead of 30 s, so that the replay outlasts the abuse, which takes about
// 40 s under TSan instead of 1 s), the clients wait longer, and the RSS,
// latency and frame-rate bounds are the ones in `kBounds` below.
#include <poll.h>
#include <signal.h>

#include <atomic>
#include <mutex>
#include <random>

#include "tests/reliability/reliability_support.h"

namespace edgecarve {
namespace {

using reliability::kMs;
using reliability::kSecond;
using reliability::Number;
using reliability::Query;
using reliability::RawClient;
using testing::BuiltProgram;
using testing::ChildProcess;
namespace fs = std::filesystem;

constexpr int kMalformedThreads = 8;
constexpr int kMalformedPerThread = 1250;  // 10,000 in all
constexpr int kSilentClients = 64;
constexpr int kMidReplyThreads = 8;
constexpr int kMidReplyPerThread = 40;
constexpr int kChurnConnections = 1000;

#if defined(__SANITIZE_THREAD__) || defined(__SANITIZE_ADDRESS__)
constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer) || __has_feature(address_sanitizer)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
#else
constexpr bool kSanitized = false;
#endif

// Limits that depend on the build. Normal builds: the bounds the test was
// written for. Sanitized builds: TSan keeps about 4 bytes of shadow per byte
// of application memory (plus its own metadata) and ASan holds freed blocks in
// a quarantine of up to 256 MB, so RSS grows with the work done whatever the
// daemon queues (measured: TSan 309 MB before the abuse and +440 MB during
// it, ASan +388 MB); every instrumented memory access costs 2-15x, so replies and
// frames take longer. The RSS bound under a sanitizer still sits far below
// what the defect it guards against would pin (64 silent clients x 32 MiB of
// queued meshes = 2 GiB before the shadow).
struct Bounds {
  int drive_frames;          // frames of the generated drive
  double drive_fps;          // its frame rate (1 m between frames either way)
  int client_timeout_s;      // receive timeout of the good, malformed and mid-reply clients
  long rss_growth_kb;        // RSS during the abuse minus RSS before
  long worst_latency_ms;     // the good client's slowest ?STATS reply
  double min_rate_fraction;  // frames/s during the abuse over frames/s before
};
constexpr Bounds kBounds = kSanitized ? Bounds{300, 2.0, 120, 1024L * 1024, 60000, 0.1}
                                      : Bounds{300, 10.0, 30, 128L * 1024, 5000, 1.0 / 3};

// One malformed or oversized request line (with its '\n'), deterministic in `k`.
std::string MalformedRequest(std::mt19937& random, int k) {
  switch (k % 10) {
    case 0: {  // random bytes without newlines
      std::string junk(1 + random() % 300, '\0');
      for (char& c : junk) {
        c = static_cast<char>(random() % 255 + 1);
        if (c == '\n') c = ' ';
      }
      return junk + "\n";
    }
    case 1:  // longer than max_request_bytes (4096)
      return std::string(4097 + random() % 20000, 'A') + "\n";
    case 2:
      return "?MESH={\"center\":[1,2],\"radius\":5};\n";
    case 3:
      return "?MESH={\"center\":[0,0,0],\"radius\":-1};\n";
    case 4:
      return "?MESH={\"path\":\"/etc/passwd\"};\n";  // no request names a file
    case 5:
      return "?WATCH={\"enable\":\"yes\",\"file\":\"../../x\"};\n";
    case 6:
      return "?STATUS\n";  // no ';'
    case 7:
      return "?" + std::string(2000, '[') + "\n";  // deep nesting
    case 8:
      return "?MESH={\"center\":[1e400,0,0],\"radius\":1};\n";
    default:
      return "?SNAPSHOT={\"path\":\"/tmp/evil.ply\"};\n";
  }
}

class SocketAbuseTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!kSanitized) {
      drive_ = testing::GenerateDrive(dir_ / "drive", kBounds.drive_frames, &why_);  // 30 s
    } else {
      drive_ = GenerateSlowDrive();  // 150 s in real time
    }
    if (drive_.empty()) GTEST_SKIP() << why_;
    ASSERT_TRUE(fs::exists(BuiltProgram("edgecarved")));
  }
  std::string Socket() const { return (dir_ / "q.sock").string(); }
  // The drive of testing::GenerateDrive at kBounds.drive_fps (same frames,
  // the same 1 m between them, so the replay lasts longer).
  fs::path GenerateSlowDrive() {
    const fs::path sim = BuiltProgram("edgecarve-sim");
    if (!fs::exists(sim)) {
      why_ = "edgecarve-sim not built at " + sim.string();
      return {};
    }
    std::string output;
    const int rc = testing::RunCommand(
        "'" + sim.string() + "' --out '" + (dir_ / "drive").string() + "' --frames " +
            std::to_string(kBounds.drive_frames) + " --fps " + std::to_string(kBounds.drive_fps) +
            " --speed " + std::to_string(kBounds.drive_fps) +
            " --width 620 --height 188 --fx 360 --fy 360 --cx 310 --cy 94"
            " --no-lidar --no-gt-mesh --supersampling 1 --seed 3",
        &output);
    if (rc != 0) {
      why_ = "edgecarve-sim failed: " + output;
      return {};
    }
    for (const auto& entry : fs::recursive_directory_iterator(dir_ / "drive")) {
      if (entry.is_directory() && entry.path().filename() == "image_00") {
        return entry.path().parent_path();
      }
    }
    why_ = "no drive folder under " + (dir_ / "drive").string();
    return {};
  }

  testing::TempDir dir_;
  fs::path drive_;
  std::string why_;
};

struct Sample {
  TimestampNs t = 0;
  double taken = 0;  // frames the core took (processed + rejected + no pose)
  long rss_kb = 0;
};

TEST_F(SocketAbuseTest, DaemonKeepsServingWithBoundedMemoryAndFrameRate) {
  std::ofstream(dir_ / "c.yaml") << "server: {max_clients: 256}\n"
                                    "snapshots: {period_s: 1, view_period_s: 0.2}\n";
  ChildProcess daemon({BuiltProgram("edgecarved").string(), "--config", (dir_ / "c.yaml").string(),
                       "--replay", drive_.string(), "--state-dir", (dir_ / "state").string(),
                       "--socket", Socket(), "--rate", "realtime"},
                      {}, dir_ / "daemon.log");
  ASSERT_TRUE(testing::WaitForSocket(Socket(), 30 * kSecond)) << daemon.Log();
  const pid_t pid = daemon.Pid();

  // Sampler: frames taken and RSS every 100 ms, from the good client's view.
  std::mutex samples_mutex;
  std::vector<Sample> samples;
  std::atomic<bool> stop_sampling{false};
  std::atomic<int> good_failures{0};
  std::atomic<int> good_replies{0};
  std::atomic<long> worst_latency_ms{0};
  std::thread sampler([&] {
    auto good = std::make_unique<RawClient>(Socket(), kBounds.client_timeout_s);
    good->Line();  // banner
    while (!stop_sampling.load()) {
      const TimestampNs asked = MonotonicNowNs();
      const nlohmann::json stats = good->Ask("?STATS;\n");
      const TimestampNs answered = MonotonicNowNs();
      if (stats.is_null() || reliability::Text(stats, "class") != "STATS") {
        ++good_failures;
        if (!daemon.Running()) return;
        good = std::make_unique<RawClient>(Socket(), kBounds.client_timeout_s);
        good->Line();
        continue;
      }
      ++good_replies;
      worst_latency_ms = std::max<long>(worst_latency_ms.load(), (answered - asked) / kMs);
      {
        std::lock_guard<std::mutex> lock(samples_mutex);
        samples.push_back({answered, Number(stats, {"frames", "taken"}),
                           reliability::ProcStatusKb(pid, "VmRSS")});
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  });
  auto window = [&](TimestampNs from, TimestampNs to, double* fps, long* max_rss) {
    std::lock_guard<std::mutex> lock(samples_mutex);
    const Sample* first = nullptr;
    const Sample* last = nullptr;
    *max_rss = 0;
    for (const Sample& s : samples) {
      if (s.t < from || s.t > to) continue;
      if (first == nullptr) first = &s;
      last = &s;
      *max_rss = std::max(*max_rss, s.rss_kb);
    }
    *fps = first != nullptr && last != first
               ? (last->taken - first->taken) / NanosToSeconds(last->t - first->t)
               : -1;
  };

  // Baseline: 6 s without abuse (after the first frames).
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const TimestampNs baseline_from = MonotonicNowNs();
  std::this_thread::sleep_for(std::chrono::seconds(6));
  const TimestampNs abuse_from = MonotonicNowNs();

  // Abuse, all at once.
  std::atomic<int> malformed_sent{0}, malformed_errors{0}, malformed_other{0};
  std::vector<std::thread> abusers;
  for (int t = 0; t < kMalformedThreads; ++t) {
    abusers.emplace_back([&, t] {
      std::mt19937 random(100 + t);
      RawClient client(Socket(), kBounds.client_timeout_s);
      if (!client.Connected() || client.Line().empty()) return;
      for (int k = 0; k < kMalformedPerThread; ++k) {
        if (!client.Send(MalformedRequest(random, k))) return;
        ++malformed_sent;
        const std::string reply = client.Line();
        if (reply.find("\"class\":\"ERROR\"") != std::string::npos) {
          ++malformed_errors;
        } else {
          ++malformed_other;
        }
      }
    });
  }
  // Clients that ask for meshes and never read.
  std::vector<std::unique_ptr<RawClient>> silent;
  for (int i = 0; i < kSilentClients; ++i) {
    auto client = std::make_unique<RawClient>(Socket(), 1);
    ASSERT_TRUE(client->Connected()) << i;
    std::string burst;
    for (int r = 0; r < 200; ++r) burst += "?MESH;\n";
    // Non-blocking send: once the kernel buffers are full the rest is dropped.
    [[maybe_unused]] ssize_t n =
        send(client->Fd(), burst.data(), burst.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    silent.push_back(std::move(client));
  }
  // Clients that disconnect in the middle of a mesh reply.
  std::atomic<int> mid_reply{0};
  for (int t = 0; t < kMidReplyThreads; ++t) {
    abusers.emplace_back([&] {
      for (int k = 0; k < kMidReplyPerThread; ++k) {
        RawClient client(Socket(), kBounds.client_timeout_s);
        if (!client.Connected() || client.Line().empty()) continue;
        client.Send("?MESH;\n");
        char some[100];
        [[maybe_unused]] ssize_t n = recv(client.Fd(), some, sizeof some, 0);
        ++mid_reply;  // the destructor closes with the reply unread
      }
    });
  }
  // Connection churn: connect and close at once.
  abusers.emplace_back([&] {
    for (int k = 0; k < kChurnConnections; ++k) RawClient client(Socket(), 1);
  });
  for (auto& t : abusers) t.join();
  const TimestampNs abuse_to = MonotonicNowNs();
  // The frame-rate comparison needs the replay to have lasted through the
  // abuse (it does in a normal build: the abuse takes about 1 s of a 30 s
  // drive; under ThreadSanitizer it may not). No ASSERT here: threads run.
  const bool replay_lasted =
      reliability::Text(Query(Socket(), "?STATUS;\n", kBounds.client_timeout_s), "state") ==
      "running";
  // The silent clients still hold their connections here; measure a little more.
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const nlohmann::json during = Query(Socket(), "?STATS;\n", kBounds.client_timeout_s);
  silent.clear();
  // The server notices the closed connections on its next epoll round; wait
  // for it (up to 30 s) instead of assuming how long that takes.
  nlohmann::json after;
  for (const TimestampNs until = MonotonicNowNs() + 30 * kSecond; MonotonicNowNs() < until;) {
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
    after = Query(Socket(), "?STATS;\n", kBounds.client_timeout_s);
    if (!after.is_null() && Number(after, {"server", "clients"}) <= 2) break;
  }
  stop_sampling = true;
  sampler.join();

  double baseline_fps = 0, abuse_fps = 0;
  long baseline_rss = 0, abuse_rss = 0;
  window(baseline_from, abuse_from, &baseline_fps, &baseline_rss);
  window(abuse_from, MonotonicNowNs(), &abuse_fps, &abuse_rss);
  const std::string summary =
      "baseline " + std::to_string(baseline_fps) + " frames/s, RSS " +
      std::to_string(baseline_rss) + " kB; abuse " + std::to_string(abuse_fps) + " frames/s, RSS " +
      std::to_string(abuse_rss) + " kB over " +
      std::to_string(NanosToSeconds(abuse_to - abuse_from)) + " s; good client " +
      std::to_string(good_replies.load()) + " replies, " + std::to_string(good_failures.load()) +
      " failures, worst " + std::to_string(worst_latency_ms.load()) + " ms; malformed " +
      std::to_string(malformed_sent.load()) + " sent, " + std::to_string(malformed_errors.load()) +
      " ERROR" + (kSanitized ? "; sanitized build" : "");
  std::fprintf(stderr, "%s\n", summary.c_str());
  ::testing::Test::RecordProperty("summary", summary);

  EXPECT_TRUE(daemon.Running()) << daemon.Log();
  EXPECT_EQ(malformed_sent.load(), kMalformedThreads * kMalformedPerThread) << summary;
  EXPECT_EQ(malformed_errors.load(), malformed_sent.load()) << summary;
  EXPECT_EQ(malformed_other.load(), 0);
  EXPECT_EQ(mid_reply.load(), kMidReplyThreads * kMidReplyPerThread);
  EXPECT_EQ(good_failures.load(), 0) << summary;
  EXPECT_LT(worst_latency_ms.load(), kBounds.worst_latency_ms) << summary;
  ASSERT_FALSE(during.is_null());
  EXPECT_GE(Number(during, {"server", "errors"}), 10000);
  EXPECT_GE(Number(during, {"server", "clients"}), kSilentClients);
  ASSERT_FALSE(after.is_null());
  EXPECT_LE(Number(after, {"server", "clients"}), 2) << after.dump();  // all gone but ours
  // Bounded memory: the 64 silent clients asked for 12,800 meshes; only a
  // bounded amount of reply bytes may be queued for them.
  ASSERT_GT(baseline_rss, 0);
  EXPECT_LT(abuse_rss, baseline_rss + kBounds.rss_growth_kb) << summary;
  // Frame rate: the core must keep at least a third of its baseline rate
  // (the abusers are 17 busy threads on a 2-core machine; a tenth under a
  // sanitizer, where the abusers' and the server's instrumented code take the
  // cores the core thread needs).
  ASSERT_GT(baseline_fps, 0) << summary;
  if (replay_lasted) {
    EXPECT_GT(abuse_fps, baseline_fps * kBounds.min_rate_fraction) << summary;
  } else {
    std::fprintf(stderr, "frame rate not compared: the replay ended during the abuse\n");
    ::testing::Test::RecordProperty("frame_rate_compared", "no");
  }
  const std::optional<int> rc = [&] {
    daemon.Signal(SIGTERM);
    return daemon.Wait(60 * kSecond);
  }();
  ASSERT_TRUE(rc.has_value());
  EXPECT_EQ(*rc, 0) << daemon.Log();
}

}  // namespace
}  // namespace edgecarve
