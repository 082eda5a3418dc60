# Lossless evaluation replay: every frame processed as fast as the core can,
# state in /tmp. Use with: edgecarved --config config/replay-mTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTax.yaml --replay DRIVE --once
state_dir: /tmp/edgecarve-replay

server:
  socket_path: /tmp/edgecaÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿ10
