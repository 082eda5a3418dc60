# Live mapping on the vehicle: a V4L2 camera and GNSS through gpsd.
# Intrinsics are the rectified pinhole model at the delivered size; the
# extrinsic is the camera pose in the vehicle (GNSS antenna / body) frame.
state_dir: /var/lib/edgecarve

sources:
  camera:
    driver: v4l2
    fx: 721.5
    fy: 721.5
    cx: 609.6
    cy: 172.9
    v4l2:
      device: /dev/video0
      width: 1242
      height: 375
      frame_rate_hz: 10
  gnss:
    driver: gpsd
    origin: [48.137154, 11.576124, 519.0]   # world anchor: lat, lon, alt (ellipsoidal)
    gpsd:
      host: 127.0.0.1
      port: 2947
  vehicle_from_camera:
    from_source: false
    translation_m: [1.5, 0.0, 1.65]
    rpy_deg: [-90, 0, -90]          # camera z forward, x right, y down; vehicle x forward

snapshots:
  period_s: 30
  keep: 10
