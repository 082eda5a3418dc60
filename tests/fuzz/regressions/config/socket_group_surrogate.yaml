server:
  socket_group: "edgeí €carve"
