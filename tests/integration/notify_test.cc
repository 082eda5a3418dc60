// sd_notify protocol with NOTIFY_SOCKET and WATCHDOG_USEC set by the test:
// READY, WATCHDOG pings, STOPPING; a core stalled on purpose stops the pings.
#include <gtest/gtest.h>
#include <signal.h>

#include <fstream>
#include <thread>

#include "tests/common/test_support.h"
#include "tests/integration/daemon_process.h"
#include "tests/integration/integration_support.h"

namespace edgecarve {
namespace {

namespace fs = std::filesystem;
using testing::BuiltProgram;
using testing::ChildProcess;

constexpr DurationNs kSecond = kNanosPerSecond;
constexpr DurationNs kMs = kNanosPerMilli;

class NotifyTest : public testing::GeneratedDriveTest<60> {
 protected:
  std::unique_ptr<ChildProcess> Start(const std::string& extra_config) {
    std::ofstream(ConfigPath()) << "snapshots: {period_s: 1}\n" << extra_config;
    return std::make_unique<ChildProcess>(
        DaemonArgs("realtime"),
        std::vector<std::string>{"NOTIFY_SOCKET=" + listener_.Path().string(),
                                 "WATCHDOG_USEC=200000"},
        dir_ / "daemon.log");
  }

  testing::NotifyListener listener_{dir_ / "notify.sock"};
};

// The cadence is measured once the replay has finished, when the core is
// idle and bumps its heartbeat every 50 ms. While it maps, one frame may take
// longer than the 100 ms check interval (a keyframe's back-end update, or any
// frame under a sanitizer on a loaded machine); the daemon then withholds the
// ping by design, so a cadence check during mapping would test the machine's
// speed, not the protocol. The stall test below covers the withholding.
TEST_F(NotifyTest, ReadyWatchdogAndStopping) {
  auto daemon = Start("");
  // READY first (no watchdog ping before the sources are open).
  std::optional<std::pair<TimestampNs, std::string>> message;
  do {
    message = listener_.Receive(20 * kSecond);
    ASSERT_TRUE(message.has_value()) << daemon->Log();
    ASSERT_NE(message->second, "WATCHDOG=1") << "a ping before READY";
  } while (message->second.find("READY=1") == std::string::npos);
  EXPECT_NE(message->second.find("MAINPID=" + std::to_string(daemon->Pid())), std::string::npos);
  // Mapping: wait for the "finished" status line (sent every second).
  bool finished = false;
  const TimestampNs finish_deadline = MonotonicNowNs() + 120 * kSecond;
  while (!finished && MonotonicNowNs() < finish_deadline) {
    auto m = listener_.Receive(5 * kSecond);
    if (m && m->second.rfind("STATUS=finished", 0) == 0) finished = true;
  }
  ASSERT_TRUE(finished) << "the replay did not finish within 120 s; " << daemon->Log();
  // Idle: every check interval (half of WATCHDOG_USEC) gives a ping, so no
  // gap may reach WATCHDOG_USEC, the point at which systemd would act.
  std::vector<TimestampNs> pings;
  const TimestampNs until = MonotonicNowNs() + 1500 * kMs;
  while (MonotonicNowNs() < until) {
    auto m = listener_.Receive(300 * kMs);
    ASSERT_TRUE(m.has_value()) << "silence of 300 ms while idle; " << daemon->Log();
    if (m->second == "WATCHDOG=1") pings.push_back(m->first);
  }
  ASSERT_GE(pings.size(), 6U);
  for (std::size_t i = 1; i < pings.size(); ++i) {
    EXPECT_LT(pings[i] - pings[i - 1], 200 * kMs) << "ping " << i;
  }
  daemon->Signal(SIGTERM);
  bool stopping = false;
  while (auto m = listener_.Receive(10 * kSecond)) {
    if (m->second.find("STOPPING=1") != std::string::npos) {
      stopping = true;
      break;
    }
  }
  EXPECT_TRUE(stopping);
  const auto status = daemon->Wait(30 * kSecond);
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(*status, 0) << daemon->Log();
}

TEST_F(NotifyTest, StalledCoreStopsThePings) {
  auto daemon = Start("debug: {stall_core_after_frames: 5}\n");
  // The first pings arrive while frames flow; then the core stalls.
  int pings_before = 0;
  TimestampNs last_ping = 0;
  TimestampNs quiet_since = 0;
  const TimestampNs until = MonotonicNowNs() + 15 * kSecond;
  while (MonotonicNowNs() < until) {
    auto m = listener_.Receive(100 * kMs);
    const TimestampNs now = MonotonicNowNs();
    if (m && m->second == "WATCHDOG=1") {
      ++pings_before;
      last_ping = m->first;
      quiet_since = 0;
    } else if (last_ping != 0 && now - last_ping > 1000 * kMs) {
      quiet_since = last_ping;
      break;  // a full second without a ping: the watchdog would fire
    }
  }
  EXPECT_GE(pings_before, 1) << daemon->Log();
  EXPECT_NE(quiet_since, 0) << "pings never stopped; " << daemon->Log();
  EXPECT_TRUE(daemon->Running());  // alive but not progressing: systemd would restart it
  EXPECT_NE(daemon->Log().find("withholding watchdog pings"), std::string::npos);
  daemon->Signal(SIGTERM);
  const auto status = daemon->Wait(5 * kSecond);
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(*status, 0) << daemon->Log();
}

}  // namespace
}  // namespace edgecarve
