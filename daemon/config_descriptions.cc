// What each configuration key does, for edgecarved.yaml(5). Keys, types and
// defaults come from the schema (config_reference.h); this is only the prose,
// keyed by dotted path ("*" matches any one segment). A unit given here
// replaces the one the key's suffix announces. The test docs/man_pages fails
// when a key of the schema has no entry or an entry matches no key.
#include "daemon/config_reference.h"

namespace edgecarve {

const std::vector<ConfigKeyText>& ConfigKeyTexts() {
  static const std::vector<ConfigKeyText> kTexts = {
      // Top level, log, server, snapshots.
      {"state_dir", "",
       "Directory of the snapshots (mesh-NNNNNN.ply and the latest.ply link) and of the retired "
       "surface chunks (retired/). Created when missing. The command line option --state-dir "
       "replaces it."},
      {"log.level", "",
       "Least severe message written to standard error (the journal under systemd)."},
      {"log.progress_period_s", "",
       "Period of the progress line when standard error is not a terminal."},
      {"server.enabled", "", "Serve the query socket (edgecarvectl(1) needs it)."},
      {"server.socket_path", "",
       "Socket the daemon binds when systemd passes none (edgecarved.socket does). The command "
       "line option --socket replaces it."},
      {"server.socket_group", "",
       "Group given to a socket the daemon binds itself (mode 0660); empty keeps the daemon's "
       "own group. The socket unit sets its own group, edgecarve-clients."},
      {"server.max_clients", "",
       "Connections served at once (64 to 4096); one more gets an ERROR reply and is closed."},
      {"server.max_request_bytes", "",
       "Longest request line; a longer one gets an ERROR reply and is skipped."},
      {"server.max_output_bytes", "",
       "Reply bytes queued for one client before it is disconnected as too slow."},
      {"server.max_mesh_bytes", "",
       "Largest reply built at once: a ?MESH part (centre and radius) and a ?CHANGES batch. The "
       "whole map is streamed whatever its size."},
      {"snapshots.period_s", "",
       "A snapshot of the map every period; 0 = only on request (edgecarvectl snapshot) and at "
       "exit."},
      {"snapshots.keep", "",
       "Numbered snapshots kept in the state directory; older ones are removed."},
      {"snapshots.final_snapshot", "", "Write a snapshot when the daemon stops."},
      {"snapshots.view_period_s", "",
       "How often the mapping thread publishes a copy of the live mesh for snapshots and ?MESH "
       "queries: the most they lag behind the map."},

      // The map on disk.
      {"map.resume", "",
       "Whether a start continues the map of the state directory: auto = live sources resume "
       "and a replay starts a new map; always; never (older maps stay on disk). --resume and "
       "--new-map replace it."},
      {"map.tile_m", "m",
       "Side of the square tiles of the local frame that frozen surface is stored in."},
      {"map.disk_budget_mb", "MiB",
       "Disk budget of the state directory: when reached, new frozen chunks are not stored "
       "(counted, logged, in STATUS) and nothing is deleted; 0 = none."},
      {"map.min_free_mb", "MiB",
       "The budget also counts as reached while the file system has less free space than this."},

      // Replay.
      // The sections of the backends (sources.replay, sources.camera.v4l2,
      // ...) are described by their registrations (drivers/<backend>/).

      // Live camera.
      {"sources.camera.driver", "",
       "Live camera backend: its options are the section of the same name under sources.camera "
       "(e.g. sources.camera.v4l2); none = no live camera. The choices are the camera backends of "
       "this build (edgecarved --version)."},
      {"sources.camera.fx", "pixels",
       "Focal length along x of the rectified pinhole camera at the delivered image size "
       "(required for a live camera)."},
      {"sources.camera.fy", "pixels", "Focal length along y of the rectified pinhole camera."},
      {"sources.camera.cx", "pixels",
       "Principal point x, (0, 0) being the centre of the top-left pixel."},
      {"sources.camera.cy", "pixels", "Principal point y."},

      // GNSS.
      {"sources.gnss.driver", "",
       "Live GNSS input, e.g. gpsd, nmea (a serial device) or nmea_log (a file of NMEA sentences "
       "replayed on the daemon clock, see sources.log_replay): its options are the section of "
       "the same name under sources.gnss; none = no GNSS. The choices are the GNSS backends of "
       "this build (edgecarved --version)."},
      {"sources.gnss.origin", "",
       "World anchor [latitude in degrees, longitude in degrees, ellipsoidal altitude in metres] "
       "of the local east-north-up frame of a new map. Empty: the first GNSS fix, persisted in "
       "the state directory's journal. A resumed map keeps its persisted origin, so that the maps "
       "of every run share one frame; every snapshot carries it. Required for CAN odometry "
       "without GNSS."},
      {"sources.gnss.min_speed_for_course_mps", "",
       "Below this speed the course over ground is noise and is not used for the heading."},

      // CAN.
      {"sources.can.driver", "",
       "CAN odometry input, e.g. socketcan or candump_log (a log written by candump -l): its "
       "options are the section of the same name under sources.can; none = no CAN. The choices "
       "are the CAN backends of this build (edgecarved --version). With CAN the "
       "poses are GNSS fused with the odometry (section sources.fusion)."},
      {"sources.can.odometry.dbc_path", "",
       "DBC file describing the messages and signals of the bus."},
      {"sources.can.odometry.*.message", "", "DBC message carrying the signal."},
      {"sources.can.odometry.*.signal", "", "DBC signal name; empty = not mapped."},
      {"sources.can.odometry.*.scale", "",
       "Factor from the signal's physical value to the SI unit (m/s, rad/s, degrees for latitude "
       "and longitude, metres, radians); 0 = derived from the unit in the DBC (km/h, m/s, mph, "
       "deg/s, rad/s, deg, rad, m)."},
      {"sources.can.odometry.yaw_rate_clockwise_positive", "",
       "The yaw rate signal counts right turns positive (many vehicles do)."},
      {"sources.can.odometry.ins_max_field_age_ns", "",
       "The fields of one INS solution travel in several frames: a sample is emitted when the "
       "latitude arrives and uses other fields at most this old."},
      {"sources.can.lenient_dbc", "",
       "Skip malformed DBC lines (logged with file:line and counted) instead of refusing the "
       "file; a mapped signal on such a line is still an error."},

      // Fusion.
      {"sources.fusion.output_rate_hz", "", "Fused pose samples per second (at least 50)."},
      {"sources.fusion.reorder_window_ns", "",
       "How long measurements are held back so that they are used in time order."},
      {"sources.fusion.max_dead_reckoning_ns", "",
       "No pose is output after this long without an accepted GNSS fix."},
      {"sources.fusion.max_odometry_age_ns", "", "Odometry older than this is stale and not used."},
      {"sources.fusion.min_quality", "",
       "Weakest GNSS fix quality used; weaker fixes are ignored."},
      {"sources.fusion.antenna_in_vehicle", "metres",
       "Position of the GNSS antenna in the vehicle frame (lever arm)."},
      {"sources.fusion.speed_noise_mps", "", "Noise (1 sigma) of one CAN speed sample."},
      {"sources.fusion.yaw_rate_noise_radps", "", "Noise (1 sigma) of one CAN yaw rate sample."},
      {"sources.fusion.odometry_rate_hz", "",
       "Nominal rate of the CAN odometry; scales the two noises above."},
      {"sources.fusion.position_walk_m_per_sqrt_s", "m/sqrt(s)",
       "Random walk of the position: motion the model does not explain (slip, bumps)."},
      {"sources.fusion.gyro_bias_walk_radps_per_sqrt_s", "rad/s/sqrt(s)",
       "Random walk of the yaw rate bias."},
      {"sources.fusion.speed_scale_walk_per_sqrt_s", "1/sqrt(s)",
       "Random walk of the speed scale factor."},
      {"sources.fusion.initial_gyro_bias_sigma_radps", "",
       "Initial uncertainty (1 sigma) of the yaw rate bias."},
      {"sources.fusion.initial_speed_scale_sigma", "",
       "Initial uncertainty (1 sigma) of the speed scale factor."},
      {"sources.fusion.course_noise_rad", "", "Noise (1 sigma) of the GNSS course over ground."},
      {"sources.fusion.min_speed_for_course_mps", "",
       "The course over ground is not used below this speed."},
      {"sources.fusion.heading_noise_rad", "",
       "Noise (1 sigma) of a heading (NMEA HDT or INS yaw)."},
      {"sources.fusion.ins_position_sigma_m", "",
       "Position uncertainty (1 sigma) of an INS solution that gives none."},
      {"sources.fusion.vertical_sigma_factor", "",
       "Vertical uncertainty as a multiple of the horizontal one."},
      {"sources.fusion.grade_walk_per_sqrt_m", "1/sqrt(m)",
       "Random walk of the road grade per square root of the distance driven."},
      {"sources.fusion.max_speed_mps", "", "Speeds above this are implausible and rejected."},
      {"sources.fusion.max_yaw_rate_radps", "",
       "Yaw rates above this are implausible and rejected."},
      {"sources.fusion.gate_chi2", "",
       "Chi-square gate on a fix's position innovation (2 degrees of freedom; 36 is about 6 "
       "sigma); a fix outside it is rejected."},
      {"sources.fusion.gate_min_m", "", "The gate is never tighter than this distance."},
      {"sources.fusion.max_consecutive_rejections", "",
       "After this many fixes rejected in a row the filter accepts the next one and restarts from "
       "it."},

      // Log replay, extrinsic, queues.
      {"sources.log_replay.pace", "",
       "Release each record of a log input (nmea_log, candump_log) when the real-time clock "
       "reaches its shifted time; false = as fast as they are read."},
      {"sources.log_replay.log_start_ns", "",
       "Log time mapped to the anchor; 0 = the earliest first record of the log inputs. Every "
       "record time t becomes t + anchor_realtime_ns - log_start_ns."},
      {"sources.log_replay.anchor_realtime_ns", "",
       "CLOCK_REALTIME instant log_start_ns maps to; 0 = when the daemon opens its sources."},
      {"sources.vehicle_from_camera.from_source", "",
       "Take the camera's pose in the vehicle frame from the replayed drive's calibration when it "
       "has one; otherwise, and for live cameras, translation_m and rpy_deg give it."},
      {"sources.vehicle_from_camera.translation_m", "",
       "Position of the camera in the vehicle frame [x, y, z]."},
      {"sources.vehicle_from_camera.rpy_deg", "",
       "Orientation of the camera in the vehicle frame [roll, pitch, yaw], R = Rz(yaw) Ry(pitch) "
       "Rx(roll)."},
      {"sources.frame_queue", "",
       "Ready frames the camera thread may queue for the core (slots = this + 2)."},
      {"sources.max_frame_lag", "",
       "The core keeps at most this many queued frames and drops older ones (counted as stale)."},
      {"sources.pose_queue", "",
       "Pose samples queued per pose source; an overflow is counted as an error."},
      {"sources.pose_wait_ms", "",
       "How long a frame newer than every pose waits for a later pose."},
      {"sources.max_pose_gap_ms", "",
       "Two poses farther apart than this do not interpolate: a frame between them is dropped."},
      {"sources.read_timeout_ms", "",
       "Timeout of one driver read: the most a stop waits for a source."},

      // Budget, debug.
      {"budget.frame_budget_ms", "",
       "Processing budget per frame; 0 = the camera's frame period measured from the timestamps. "
       "Not used with --rate max."},
      {"budget.degrade_after", "",
       "Frames over budget in a row before the core degrades one level."},
      {"budget.recover_after", "", "Frames within budget in a row before it recovers one level."},
      {"budget.max_level", "",
       "Deepest degradation level: each level gives the front-end a smaller share of the budget "
       "and lets more keyframe updates queue for the back-end."},
      {"debug.stall_core_after_frames", "",
       "Test hook: the mapping thread stops making progress after this many frames, so that "
       "the systemd watchdog fires; 0 = never."},

      // Recording (daemon/recorder.h, docs/RECORDING.md).
      {"record.dir", "",
       "Record every frame the core processes, with the pose it used, the calibration, this "
       "configuration and the raw CAN frames and GNSS lines of live pose inputs, into this "
       "folder, which edgecarved --replay reads (docs/RECORDING.md). "
       "Empty = no recording. A folder that already holds a recording is kept; the run records "
       "into DIR-2 (DIR-3, ...) instead. The command line option --record replaces it."},
      {"record.max_bytes", "bytes",
       "Recording stops before it would grow past this (counted, logged, STATUS record.state "
       "limit_reached); mapping goes on. 0 = no limit."},
      {"record.min_free_mb", "",
       "While the file system of the recording has less free space than this, frames and raw "
       "lines are not recorded (counted in STATS record.dropped_low_space and lines_dropped), "
       "so that recording never takes the room the map needs; recording resumes when space "
       "comes back. 0 = record until the disk is full."},
      {"record.queue_frames", "",
       "Frames waiting for the recorder thread (1 to 1024); when the disk does not keep up, "
       "further frames are not recorded (counted in STATS record.dropped_queue_full), the core "
       "never waits."},
      {"record.queue_lines", "",
       "Raw CAN frames and GNSS lines waiting for the recorder thread (16 to 1000000); further "
       "lines are not recorded (counted in STATS record.lines_dropped)."},
      {"record.png_compression", "",
       "zlib level of the recorded PNG frames, 0 to 9 (1: fast; 9: smallest and slowest)."},

      // Front-end.
      {"frontend.detector", "",
       "Points tracked: edge_points (Canny edges sampled along their chains, the method of "
       "Romanoni and Matteucci), harris or fast corners."},
      {"frontend.keyframe_period", "",
       "A keyframe (new points, estimation, carving) every this many frames."},
      {"frontend.edge_points.blur_kernel_px", "",
       "Gaussian blur kernel before Canny, odd; 1 = no blur."},
      {"frontend.edge_points.blur_sigma_px", "", "Gaussian blur sigma."},
      {"frontend.edge_points.canny_high", "grey levels",
       "Canny high hysteresis threshold (3x3 Sobel gradient)."},
      {"frontend.edge_points.canny_low_ratio", "",
       "Canny low threshold as a fraction of the high one, in (0, 1]."},
      {"frontend.edge_points.chain_step_px", "",
       "One point every this many pixels along each edge chain."},
      {"frontend.edge_points.min_chain_length_px", "",
       "Edge chains shorter than this are ignored as noise."},
      {"frontend.corners.max_corners", "", "Harris: at most this many corners per keyframe."},
      {"frontend.corners.harris_quality", "",
       "Harris: least score kept, as a fraction of the best corner's."},
      {"frontend.corners.harris_min_distance_px", "",
       "Harris: least distance between two corners."},
      {"frontend.corners.harris_block_size_px", "", "Harris: averaging block size."},
      {"frontend.corners.harris_k", "", "Harris: free parameter k of the corner score."},
      {"frontend.corners.fast_threshold", "grey levels", "FAST: intensity difference threshold."},
      {"frontend.klt.window_px", "", "KLT search window side, odd."},
      {"frontend.klt.max_level", "",
       "Pyramid levels above the base image for a track's first step."},
      {"frontend.klt.predicted_max_level", "",
       "Pyramid levels above the base image for a track whose position is predicted from its "
       "depth (at most max_level)."},
      {"frontend.klt.max_iterations", "", "KLT iterations per pyramid level."},
      {"frontend.klt.epsilon_px", "", "KLT stops when its update is smaller than this."},
      {"frontend.klt.min_eigen_threshold", "",
       "Least minimum eigenvalue of a tracking window (OpenCV minEigThreshold); flatter windows "
       "are lost."},
      {"frontend.klt.predict_from_poses", "",
       "Start KLT where the known poses predict the point instead of at its previous position."},
      {"frontend.klt.forward_backward_check", "",
       "Track each match back and drop it when it does not return to its start."},
      {"frontend.klt.forward_backward_max_px", "", "Largest forward-backward error kept."},
      {"frontend.klt.forward_backward_along_edge_factor", "",
       "For an edge-point the forward-backward error along its edge counts this many times less "
       "(at least 1; 1 = the same in every direction)."},
      {"frontend.filters.max_epipolar_distance_px", "",
       "A match farther than this from its epipolar line is dropped."},
      {"frontend.filters.min_displacement_px", "",
       "A motion smaller than this in one frame ends the track."},
      {"frontend.filters.min_track_length", "observations",
       "Ended tracks with fewer observations are discarded."},
      {"frontend.filters.max_track_length", "observations",
       "A live track reaching this many observations at a keyframe is ended and estimated there; "
       "0 = never."},
      {"frontend.filters.min_epipolar_baseline_m", "",
       "Below this camera motion the epipolar test is skipped (the geometry is undefined)."},
      {"frontend.filters.min_edge_epipolar_angle_deg", "",
       "An edge-point whose edge runs within this angle of its epipolar line is not started; 0 = "
       "off."},
      {"frontend.filters.min_track_spacing_px", "", "No new point this close to an active track."},
      {"frontend.filters.border_px", "", "Matches closer than this to the image border are lost."},
      {"frontend.estimation.max_iterations", "",
       "Gauss-Newton iterations of the point refinement."},
      {"frontend.estimation.convergence_step_m", "",
       "Gauss-Newton stops when its step is smaller than this."},
      {"frontend.estimation.max_mean_reprojection_px", "",
       "A point whose mean reprojection error exceeds this is rejected."},
      {"frontend.estimation.max_range_m", "",
       "Points farther than this from every camera are rejected."},
      {"frontend.estimation.min_depth_m", "",
       "Points closer than this to a camera, or behind it, are rejected."},
      {"frontend.estimation.min_triangulation_angle_deg", "",
       "Least angle between two of a point's viewing rays."},
      {"frontend.estimation.min_baseline_m", "",
       "Camera centres closer than this give no depth and the point is rejected."},
      {"frontend.estimation.pixel_sigma_px", "",
       "Assumed tracking noise across an edge, for the uncertainty test."},
      {"frontend.estimation.along_edge_sigma_factor", "",
       "Tracking noise along an edge as a multiple of the noise across it (at least 1)."},
      {"frontend.estimation.max_position_sigma_m", "",
       "Largest standard deviation of a point's position (mostly its depth) under that noise "
       "model; less certain points are rejected. .inf = off."},
      {"frontend.estimation.weighted_refinement", "",
       "Weight the Gauss-Newton residuals of edge-points with the same noise model; false = "
       "plain pixel errors."},
      {"frontend.max_active_tracks", "", "Hard cap on tracked points, whatever the budget."},
      {"frontend.num_threads", "",
       "Threads of the point estimation (the results do not depend on it)."},
      {"frontend.budget_tracking_share", "",
       "Share of the frame budget tracking may use before the budget policy caps the tracks."},

      // Carving.
      {"carving.w1", "votes", "Vote of each cell a viewing ray traverses (rounded to 0.001)."},
      {"carving.w2", "votes",
       "Vote of the cells beside a traversed cell (Inverse Cone Heuristic)."},
      {"carving.w3", "votes", "Vote of the neighbours of those."},
      {"carving.inverse_cone_enabled", "",
       "Spread votes to the neighbours of traversed cells; false = w1 only."},
      {"carving.free_vote_threshold", "votes", "A cell is free space when its votes reach this."},
      {"carving.require_traversal", "",
       "A cell may join or leave the carved space only when at least one ray traversed it."},
      {"carving.bridge_max_cells", "",
       "A free cell the single-cell manifold test refuses may join O (or leave it) together with "
       "at most this many cells of its vertices' stars that keep every vertex regular; 0 = "
       "never. Without bridges the map closes over free space (docs/CARVING.md, Free space)."},
      {"carving.body_box_m", "m",
       "The vehicle body in the camera frame (x right, y down, z forward): x_min x_max y_min "
       "y_max z_min z_max, known free space at every camera; [] = none. The default is the KITTI "
       "car seen from its camera 0, 1.65 m above the road."},
      {"carving.body_refresh_m", "m",
       "Cameras within this distance of the newest one have their body box carved again in "
       "every update (cells an insertion replaced get the flag back)."},
      {"carving.moving_removal_enabled", "",
       "Remove points that later cameras saw through (moving objects triangulated at a wrong "
       "depth, Romanoni & Matteucci ICIAP 2015) with their rays, repairing the manifold locally "
       "(docs/MOVING_OBJECTS.md). Off by default: on the generated traffic drives it removed "
       "few of the points on movers."},
      {"carving.moving_min_rays", "",
       "A point is removed when at least this many rays of cameras newer than all its views "
       "pass it toward points beyond it."},
      {"carving.moving_min_cameras", "", "Those rays come from at least this many cameras."},
      {"carving.moving_min_beyond_m", "m",
       "A ray passes a point when its own point lies at least this far beyond it (and "
       "moving_beyond_ratio of the point's depth)."},
      {"carving.moving_beyond_ratio", "",
       "The same margin as a share of the point's depth along the ray."},
      {"carving.moving_pass_angle_deg", "deg",
       "A ray passes a point when it comes within this angle of it, seen from its camera."},
      {"carving.moving_max_gap_deg", "deg",
       "The passing rays must surround the point: the largest angle between their sides of it "
       "at most this. A point on a static surface, pole or sign edge is passed on one side only."},
      {"carving.moving_max_level_rays", "",
       "At most this many later rays near the point's direction may end at its depth (a surface "
       "seen there: the point may be on it)."},
      {"carving.moving_max_checks", "", "Points examined per update (time budget)."},
      {"carving.moving_max_removals", "", "Points removed per update (time budget)."},
      {"carving.cone_stop_m", "",
       "A traversed cell spreads votes only when all its vertices are at least this far from the "
       "ray's point; 0 = along the whole ray."},
      {"carving.steiner_step_m", "",
       "Spacing of the Steiner grid points added around the cameras."},
      {"carving.steiner_radius_m", "",
       "Steiner points are added within this distance of a camera."},
      {"carving.max_ray_length_m", "",
       "Viewing rays longer than this are not used; a point with no usable ray is rejected."},
      {"carving.max_rays_per_point", "",
       "Viewing rays carved per point, spread over its track; 0 = one per observation."},
      {"carving.shrink_rings", "vertex rings",
       "Rings of vertices added around a new point's conflict zone when the manifold is shrunk "
       "before insertion."},
      {"carving.max_shrink_rings", "vertex rings",
       "Each retry of a deferred point adds a ring, up to this many."},
      {"carving.retirement_enabled", "",
       "Freeze and release the space far behind the newest camera, which bounds the memory."},
      {"carving.retire_distance_m", "",
       "Cells whose vertices are all farther than this from the newest camera are retired; must "
       "exceed steiner_radius_m + steiner_step_m."},
      {"carving.retire_bucket_m", "", "Size of the vertex buckets scanned for retirement."},
      {"carving.retire_removal_spread", "updates",
       "Removing retired vertices is spread over updates: each removes this fraction (1/N) of the "
       "waiting ones; 1 = all at once."},
      {"carving.max_points", "points",
       "New points are rejected (and counted) once the triangulation holds this many."},
      {"carving.max_cells", "cells",
       "No insertion takes the triangulation beyond this many cells."},
      {"carving.exclude_steiner_triangles", "",
       "Leave triangles with a Steiner vertex out of the mesh (it stays a 2-manifold)."},
      {"carving.artifact_angle_deg", "",
       "A component of traversed cells outside the carved space counts as a critical artifact "
       "when one of its edges subtends more than this angle at a camera."},
  };
  return kTexts;
}

}  // namespace edgecarve
