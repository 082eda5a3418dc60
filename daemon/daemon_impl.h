// Private state of RunDaemon, shared by daemon.cc (lifecycle) and
// daemon_report.cc (STATUS/STATS objects, progress, summary).
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "daemon/chunk_store.h"
#include "daemon/core_loop.h"
#include "daemon/daemon.h"
#include "daemon/frame_queue.h"
#include "daemon/live_sources.h"
#include "daemon/map_builder.h"
#include "daemon/map_storage.h"
#include "daemon/notifier.h"
#include "daemon/pipeline.h"
#include "daemon/pose_queue.h"
#include "daemon/recorder.h"
#include "daemon/server.h"
#include "daemon/snapshot_writer.h"
#include "daemon/source_threads.h"

namespace edgecarve {

class RetiredSurfaceSink;

class DaemonImpl final : public MapQuery {
 public:
  DaemonImpl(const DaemonOptions& options, const DaemonRunOptions& run);
  ~DaemonImpl() override;
  int Run();

  // MapQuery (server thread).
  nlohmann::json Status() const override;
  nlohmann::json Stats() const override;
  std::shared_ptr<const MapView> View() const override;
  std::uint64_t SnapshotSequence() const override;
  void RequestSnapshot() override;

 private:
  void Setup();
  void OpenLiveSources();
  // With record.dir: the recording's folder, header and configuration, and
  // the recorder thread's object (started with the other threads).
  void OpenRecorder(const RecordingHeader& header);
  nlohmann::json RecordJson() const;  // the "record" object of STATUS and STATS
  void MainLoop();
  void Shutdown();
  void Reload();
  // Replay only: every accepted front-end point into <state_dir>/points.ply.
  void WriteAcceptedPoints();
  void Progress(bool final_line);
  std::string StatusLine() const;
  nlohmann::json DiskJson() const;  // the "disk" object of STATUS and STATS
  void PrintSummary(const std::optional<SnapshotEvent>& final_snapshot);

  DaemonOptions options_;
  DaemonRunOptions run_;
  const TimestampNs start_ns_;
  std::atomic<const char*> state_{"starting"};

  std::unique_ptr<LiveSources> live_;  // live runs: views of the sources for the status
  std::unique_ptr<CameraSource> camera_;
  std::vector<std::unique_ptr<PoseSource>> pose_sources_;
  std::unique_ptr<FrameQueue> frame_queue_;
  std::vector<std::unique_ptr<PoseQueue>> pose_queues_;
  std::unique_ptr<MapStorage> storage_;  // before chunks_, which uses it
  std::unique_ptr<ChunkStore> chunks_;
  std::unique_ptr<RetiredSurfaceSink> sink_;
  std::unique_ptr<MapBuilder> builder_;
  bool carried_on_ = false;  // the back-end went on from an earlier run's live surface
  EdgecarvePipeline* pipeline_ = nullptr;  // builder_, when it is the production pipeline
  std::unique_ptr<Recorder> recorder_;     // before core_, which offers it frames
  std::unique_ptr<CoreLoop> core_;
  std::unique_ptr<SnapshotWriter> snapshots_;
  std::unique_ptr<Server> server_;
  std::unique_ptr<CameraThread> camera_thread_;
  std::vector<std::unique_ptr<PoseThread>> pose_threads_;
  SystemdNotifier notifier_;
  int signal_fd_ = -1;
  bool tty_ = false;
  TimestampNs last_progress_ns_ = 0;
  TimestampNs last_status_ns_ = 0;
  std::uint64_t frames_total_ = 0;       // recorded drives only
  std::string drive_label_;              // the recorded drive, "" for live sources
  std::string drive_rate_ = "realtime";  // its pacing; live sources run in real time
  bool keep_points_ = false;             // write the accepted points at the end (drives only)
  GeoOrigin drive_origin_;               // the drive's frame, for those points
  std::string drive_frame_;
  std::string source_label_;
};

}  // namespace edgecarve
