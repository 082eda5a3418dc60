# Lossless evaluation replay: every frame processed as fast as the core can,
# state in /tmp. Use with: edgecarved --config config/replay-max.yaml --replay DRIVE --once
state_dir: /tmp/edgecarve-replay

server:
  socket_path: /tmp/edgecarve-replay.sock

snapshots:
  period_s: 2
  keep: 3

sources:
  replay:
    rate: max
  vehicle_from_camera:
    from_source: true

frontend:
  keyframe_period: 5
  edge_points:
    chain_step_px: 10
