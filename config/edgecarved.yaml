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

frontend:
  estimation:
    # The front-end's default, 0.16 m, keeps its point cloud within 0.5 m of
    # the surface. The mesh gains from the farther, less certain points: the
    # rays still carve the right free space and the surface reaches farther
    # (KITTI sample: mean Velodyne-to-mesh distance 0.27 m instead of 0.57 m,
    # mesh-to-Velodyne 0.51 m instead of 0.44 m; docs/CARVING.md).
    max_position_sigma_m: 1.0
