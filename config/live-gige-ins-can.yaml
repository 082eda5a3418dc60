# Live mapping with a GigE Vision camera (Aravis) and a GNSS/INS unit that
# sends its solution on CAN (latitude, longitude, altitude, roll, pitch,
# heading), plus the vehicle speed and yaw rate for dead reckoning between
# INS frames. No separate GNSS receiver: the INS is the position source.
state_dir: /var/lib/edgecarve

sources:
  camera:
    driver: aravis
    fx: 1100.0
    fy: 1100.0
    cx: 968.0
    cy: 608.0
    aravis:
      camera: "Basler-acA1920-40gm-12345678@192.168.10.20"
      width: 1936
      height: 1216
      frame_rate_hz: 10
      packet_socket: false          # the unit runs without CAP_NET_RAW; raise net.core.rmem_max
  gnss:
    origin: [48.137154, 11.576124, 519.0]   # world anchor (required for CAN/INS poses too)
  can:
    driver: socketcan
    socketcan:
      interface: can1
    odometry:
      dbc_path: /etc/edgecarve/vehicle.dbc
      vehicle_speed: {message: VehicleDynamics, signal: VehicleSpeed}
      yaw_rate: {message: VehicleDynamics, signal: YawRate}
      ins_latitude: {message: InsPosition, signal: Latitude}
      ins_longitude: {message: InsPosition, signal: Longitude}
      ins_altitude: {message: InsAltitude, signal: Altitude}
      ins_roll: {message: InsAttitude, signal: Roll}
      ins_pitch: {message: InsAttitude, signal: Pitch}
      # ins_yaw takes the OXTS convention (0 = east, counter-clockwise); a
      # heading clockwise from north (like this DBC's InsAttitude.Heading)
      # must not be mapped there. Without it, yaw comes from the odometry.
  fusion:
    output_rate_hz: 100
  vehicle_from_camera:
    from_source: false
    translation_m: [1.9, 0.0, 1.55]
    rpy_deg: [-90, 0, -90]

snapshots:
  period_s: 30
  keep: 10
