state_dir: /tmp/edgecarve-replay
sources:
  replay:
    path: /data/À¯..À¯etc
