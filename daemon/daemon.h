// edgecarved: wires sources, queues, the core, snapshots, the server and
// systemd together, and runs until SIGTERM/SIGINT (or, with `once`, until the
// replay is fully processed).
//
// Threads: one per source (camera, each pose source), the core, the
// snapshot writer, the server; the main thread handles signals (signalfd),
// the watchdog, progress output and shutdown. Signals are blocked in every
// thread and read from the signalfd only.
// Shutdown (SIGTERM/SIGINT): sources stop, the core finishes its current
// frame and flushes pending work, a final snapshot is written, STOPPING is
// sent, exit status 0 (typically well under 2 s).
// SIGHUP: re-reads the configuration file and applies log.level and
// log.progress_period_s; other changes are reported and need a restart.
// Logs go to stderr (journald under systemd), which needs no reopening.
#pragma once

#include <memory>
#include <string>

#include "daemon/options.h"

namespace edgecarve {

struct DaemonRunOptions {
  std::string config_path;  // for SIGHUP reloads; "" = none
  bool once = false;        // exit after the replay with a final snapshot
};

// Returns the process exit status; every error is logged before returning.
int RunDaemon(const DaemonOptions& options, const DaemonRunOptions& run);

}  // namespace edgecarve
