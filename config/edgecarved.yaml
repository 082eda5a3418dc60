# edgecarved configuration (installed as /etc/edgecarve/edgecarved.yaml).
# Every key is optional; omitted keys keep the defaults documented in
# docs/DAEMON.md. `edgecarved --check-config FILE` validates a file.

state_dir: /var/lib/edgecarve   # snapshots and retired surface chunks

log:
  level: info                   # debug | info | warning | error
  progress_period_s: 5

server:
  socket_path: /run/edgecarve.sock   # ignored when systemd passes the socket
  socket_group: ""                   # group of the socket (mode 0660); "" = the daemon's
  max_clients: 64
  max_request_bytes: 4096

snapshots:
  period_s: 10                  # 0 = only on request and at exit
  keep: 5

sources:
  frame_queue: 4
  max_frame_lag: 2
  pose_queue: 4096
  pose_wait_ms: 200
  max_pose_gap_ms: 500

budget:
  frame_budget_ms: 0            # 0 = the camera's frame period

record:                         # docs/RECORDING.md; --record DIR sets dir
  dir: ""                       # "" = no recording
  max_bytes: 8589934592         # recording stops before it passes this; mapping goes on
  min_free_mb: 512              # below this much free disk nothing is recorded (counted)
  queue_frames: 16              # frames waiting for the disk; more are dropped (counted)

# frontend: and carving: take every key of FrontendOptions and CarverOptions
# (core/frontend/frontend_options.h, core/carving/carver_options.h); their
# defaults are the measured best configuration, so none is set here
# (docs/CARVING.md, "Why these defaults", has the figures behind them).
