# Live mapping with a USB (V4L2) camera, an NMEA receiver on a serial port
# and CAN odometry (vehicle speed + yaw rate) fused into a 100 Hz pose
# stream (drivers/fusion). The DBC describes the vehicle bus; only the
# mapped signals are needed. Malformed DBC lines are skipped and reported
# (lenient_dbc); a mapped signal that cannot be found disables CAN odometry
# (logged, poses from GNSS alone).
state_dir: /var/lib/edgecarve

sources:
  camera:
    driver: v4l2
    fx: 640.0
    fy: 640.0
    cx: 320.0
    cy: 240.0
    v4l2:
      device: /dev/video0
      width: 640
      height: 480
      frame_rate_hz: 15
  gnss:
    driver: nmea
    origin: [48.137154, 11.576124, 519.0]   # world anchor: lat, lon, ellipsoidal height
    nmea:
      device: /dev/ttyACM0
      baud: 115200
  can:
    driver: socketcan
    socketcan:
      interface: can0
    odometry:
      dbc_path: /etc/edgecarve/vehicle.dbc
      vehicle_speed: {message: VehicleDynamics, signal: VehicleSpeed}
      yaw_rate: {message: VehicleDynamics, signal: YawRate}
  fusion:
    output_rate_hz: 100
    antenna_in_vehicle: [0.0, 0.0, 1.5]    # GNSS antenna in the vehicle frame, metres
  vehicle_from_camera:
    from_source: false
    translation_m: [1.2, 0.0, 1.4]
    rpy_deg: [-90, 0, -90]                 # camera z forward, x right, y down; vehicle x forward

snapshots:
  period_s: 30
  keep: 10
