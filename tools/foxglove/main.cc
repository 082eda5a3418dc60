// edgecarve-foxglove: serves a running edgecarved's map to Foxglove
// (tools/foxglove/bridge.h, docs/FOXGLOVE.md).
#include <signal.h>

#include <cstdio>
#include <string>
#include <vector>

#include "core/common/error.h"
#include "core/common/log.h"
#include "tools/foxglove/bridge.h"

int main(int argc, char** argv) {
  using edgecarve::foxglove::BridgeOptions;
  BridgeOptions options;
  bool help = false;
  const std::string problem = edgecarve::foxglove::ParseBridgeArgs(
      std::vector<std::string>(argv, argv + argc), &options, &help);
  if (help) {
    std::fputs(edgecarve::foxglove::BridgeUsage().c_str(), stdout);
    return 0;
  }
  if (!problem.empty()) {
    std::fprintf(stderr, "edgecarve-foxglove: %s\n\n%s", problem.c_str(),
                 edgecarve::foxglove::BridgeUsage().c_str());
    return 2;
  }
  // SIGINT/SIGTERM end the program through sigwait on this thread; block
  // them before any thread starts so that none of those receives them.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  signal(SIGPIPE, SIG_IGN);
  try {
    edgecarve::foxglove::Bridge bridge(options);
    const int port = bridge.Listen();
    bridge.Start();
    std::printf("edgecarve-foxglove: serving ws://%s:%d (daemon %s)\n",
                options.address.find(':') != std::string::npos
                    ? ("[" + options.address + "]").c_str()
                    : options.address.c_str(),
                port, options.socket_path.c_str());
    std::fflush(stdout);
    int signo = 0;
    sigwait(&stop_signals, &signo);
    bridge.Stop();
    const auto& c = bridge.Counters();
    std::printf(
        "edgecarve-foxglove: stopped: %llu viewer(s) served, %llu messages, %llu bytes sent, "
        "%llu dropped, %llu stall disconnects, %llu protocol errors\n",
        static_cast<unsigned long long>(c.viewers_total.load()),
        static_cast<unsigned long long>(c.messages_sent.load()),
        static_cast<unsigned long long>(c.bytes_sent.load()),
        static_cast<unsigned long long>(c.dropped_messages.load()),
        static_cast<unsigned long long>(c.stall_disconnects.load()),
        static_cast<unsigned long long>(c.protocol_errors.load()));
    return 0;
  } catch (const edgecarve::InputError& e) {
    std::fprintf(stderr, "edgecarve-foxglove: %s\n", e.what());
    return 1;
  }
}
