// The YAML schema: one list of keys per options struct, walked by a visitor.
//
// The same walk parses (config.cc), prints the effective configuration and
// locates the key behind a failed Check(), so a field added here is parsed,
// logged and validated without further code. Keys are the field names.
#pragma once

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "core/carving/carver_options.h"
#include "core/frontend/frontend_options.h"
#include "daemon/options.h"

namespace edgecarve {

template <typename E>
using EnumNames = std::initializer_list<std::pair<const char*, E>>;

inline constexpr EnumNames<ConfigLogLevel> kLogLevelNames = {{"debug", ConfigLogLevel::kDebug},
                                                             {"info", ConfigLogLevel::kInfo},
                                                             {"warning", ConfigLogLevel::kWarning},
                                                             {"error", ConfigLogLevel::kError}};
inline constexpr EnumNames<DetectorKind> kDetectorNames = {
    {"edge_points", DetectorKind::kEdgePoints},
    {"harris", DetectorKind::kHarris},
    {"fast", DetectorKind::kFast}};

// A backend's options (drivers/registry/backend_registry.h) seen through
// the schema visitor V: each field goes to V's Field or Choice.
template <typename V>
class OptionVisitorFor final : public OptionVisitor {
 public:
  explicit OptionVisitorFor(V& v) : v_(v) {}
  void Field(const char* key, bool& value) override { v_.Field(key, value); }
  void Field(const char* key, int& value) override { v_.Field(key, value); }
  void Field(const char* key, std::int64_t& value) override { v_.Field(key, value); }
  void Field(const char* key, double& value) override { v_.Field(key, value); }
  void Field(const char* key, std::string& value) override { v_.Field(key, value); }
  void Choice(const char* key, std::size_t& index, const std::vector<std::string>& names) override {
    v_.Choice(key, index, names);
  }

 private:
  V& v_;
};

template <typename V>
void VisitOptions(V& v, BackendOptions& o) {
  OptionVisitorFor<V> adapter(v);
  o.Visit(adapter);
}

// One section per registered backend, named after it.
template <typename V>
void VisitBackends(V& v, BackendOptionSet& set) {
  for (auto& [name, options] : set.Entries()) v.Section(name.c_str(), *options);
}

// `driver`: "none" or the name of a registered backend of the kind.
template <typename V, typename B>
void VisitDriver(V& v, std::string& driver, const std::vector<B>& backends) {
  std::vector<std::string> names{kNoDriver};
  std::size_t index = 0;
  for (const B& b : backends) {
    if (b.info.name == driver) index = names.size();
    names.push_back(b.info.name);
  }
  v.Choice("driver", index, names);
  driver = names[index];
}

template <typename V>
void VisitOptions(V& v, LogOptions& o) {
  v.Enum("level", o.level, kLogLevelNames);
  v.Field("progress_period_s", o.progress_period_s);
}

template <typename V>
void VisitOptions(V& v, ServerOptions& o) {
  v.Field("enabled", o.enabled);
  v.Field("socket_path", o.socket_path);
  v.Field("socket_group", o.socket_group);
  v.Field("max_clients", o.max_clients);
  v.Field("max_request_bytes", o.max_request_bytes);
  v.Field("max_output_bytes", o.max_output_bytes);
  v.Field("max_mesh_bytes", o.max_mesh_bytes);
}

template <typename V>
void VisitOptions(V& v, SnapshotOptions& o) {
  v.Field("period_s", o.period_s);
  v.Field("keep", o.keep);
  v.Field("final_snapshot", o.final_snapshot);
  v.Field("view_period_s", o.view_period_s);
}

template <typename V>
void VisitOptions(V& v, ExtrinsicOptions& o) {
  v.Field("from_source", o.from_source);
  v.Field("translation_m", o.translation_m);
  v.Field("rpy_deg", o.rpy_deg);
}

inline constexpr EnumNames<ResumeMode> kResumeModeNames = {
    {"auto", ResumeMode::kAuto}, {"always", ResumeMode::kAlways}, {"never", ResumeMode::kNever}};

template <typename V>
void VisitOptions(V& v, MapOptions& o) {
  v.Enum("resume", o.resume, kResumeModeNames);
  v.Field("tile_m", o.tile_m);
  v.Field("disk_budget_mb", o.disk_budget_mb);
  v.Field("min_free_mb", o.min_free_mb);
}

inline constexpr EnumNames<FixQuality> kFixQualityNames = {{"gps", FixQuality::kGps},
                                                           {"dgps", FixQuality::kDgps},
                                                           {"pps", FixQuality::kPps},
                                                           {"rtk_fixed", FixQuality::kRtkFixed},
                                                           {"rtk_float", FixQuality::kRtkFloat}};

template <typename V>
void VisitOptions(V& v, LiveCameraOptions& o) {
  VisitDriver(v, o.driver, BuiltInBackends().Cameras());
  v.Field("fx", o.fx);
  v.Field("fy", o.fy);
  v.Field("cx", o.cx);
  v.Field("cy", o.cy);
  VisitBackends(v, o.backends);
}

template <typename V>
void VisitOptions(V& v, LiveGnssOptions& o) {
  VisitDriver(v, o.driver, BuiltInBackends().Gnss());
  v.Field("origin", o.origin);
  v.Field("min_speed_for_course_mps", o.min_speed_for_course_mps);
  VisitBackends(v, o.backends);
}

template <typename V>
void VisitOptions(V& v, CanSignalMapping& o) {
  v.Field("message", o.message);
  v.Field("signal", o.signal);
  v.Field("scale", o.scale);
}

template <typename V>
void VisitOptions(V& v, CanOdometryOptions& o) {
  v.Field("dbc_path", o.dbc_path);
  v.Section("vehicle_speed", o.vehicle_speed);
  v.Section("wheel_speed_fl", o.wheel_speed_fl);
  v.Section("wheel_speed_fr", o.wheel_speed_fr);
  v.Section("wheel_speed_rl", o.wheel_speed_rl);
  v.Section("wheel_speed_rr", o.wheel_speed_rr);
  v.Section("yaw_rate", o.yaw_rate);
  v.Field("yaw_rate_clockwise_positive", o.yaw_rate_clockwise_positive);
  v.Section("ins_latitude", o.ins_latitude);
  v.Section("ins_longitude", o.ins_longitude);
  v.Section("ins_altitude", o.ins_altitude);
  v.Section("ins_roll", o.ins_roll);
  v.Section("ins_pitch", o.ins_pitch);
  v.Section("ins_yaw", o.ins_yaw);
  v.Field("ins_max_field_age_ns", o.ins_max_field_age_ns);
}

template <typename V>
void VisitOptions(V& v, LiveCanOptions& o) {
  VisitDriver(v, o.driver, BuiltInBackends().Can());
  VisitBackends(v, o.backends);
  v.Section("odometry", o.odometry);
  v.Field("lenient_dbc", o.lenient_dbc);
}

// Every FusionOptions field except `origin`, which is sources.gnss.origin.
template <typename V>
void VisitOptions(V& v, FusionOptions& o) {
  v.Field("output_rate_hz", o.output_rate_hz);
  v.Field("reorder_window_ns", o.reorder_window_ns);
  v.Field("max_dead_reckoning_ns", o.max_dead_reckoning_ns);
  v.Field("max_odometry_age_ns", o.max_odometry_age_ns);
  v.Enum("min_quality", o.min_quality, kFixQualityNames);
  v.Field("antenna_in_vehicle", o.antenna_in_vehicle);
  v.Field("speed_noise_mps", o.speed_noise_mps);
  v.Field("yaw_rate_noise_radps", o.yaw_rate_noise_radps);
  v.Field("odometry_rate_hz", o.odometry_rate_hz);
  v.Field("position_walk_m_per_sqrt_s", o.position_walk_m_per_sqrt_s);
  v.Field("gyro_bias_walk_radps_per_sqrt_s", o.gyro_bias_walk_radps_per_sqrt_s);
  v.Field("speed_scale_walk_per_sqrt_s", o.speed_scale_walk_per_sqrt_s);
  v.Field("initial_gyro_bias_sigma_radps", o.initial_gyro_bias_sigma_radps);
  v.Field("initial_speed_scale_sigma", o.initial_speed_scale_sigma);
  v.Field("course_noise_rad", o.course_noise_rad);
  v.Field("min_speed_for_course_mps", o.min_speed_for_course_mps);
  v.Field("heading_noise_rad", o.heading_noise_rad);
  v.Field("ins_position_sigma_m", o.ins_position_sigma_m);
  v.Field("vertical_sigma_factor", o.vertical_sigma_factor);
  v.Field("grade_walk_per_sqrt_m", o.grade_walk_per_sqrt_m);
  v.Field("max_speed_mps", o.max_speed_mps);
  v.Field("max_yaw_rate_radps", o.max_yaw_rate_radps);
  v.Field("gate_chi2", o.gate_chi2);
  v.Field("gate_min_m", o.gate_min_m);
  v.Field("max_consecutive_rejections", o.max_consecutive_rejections);
}

template <typename V>
void VisitOptions(V& v, LogReplayOptions& o) {
  v.Field("pace", o.pace);
  v.Field("log_start_ns", o.log_start_ns);
  v.Field("anchor_realtime_ns", o.anchor_realtime_ns);
}

template <typename V>
void VisitOptions(V& v, SourceOptions& o) {
  VisitBackends(v, o.drives);
  v.Section("camera", o.camera);
  v.Section("gnss", o.gnss);
  v.Section("can", o.can);
  v.Section("fusion", o.fusion);
  v.Section("log_replay", o.log_replay);
  v.Section("vehicle_from_camera", o.vehicle_from_camera);
  v.Field("frame_queue", o.frame_queue);
  v.Field("max_frame_lag", o.max_frame_lag);
  v.Field("pose_queue", o.pose_queue);
  v.Field("pose_wait_ms", o.pose_wait_ms);
  v.Field("max_pose_gap_ms", o.max_pose_gap_ms);
  v.Field("read_timeout_ms", o.read_timeout_ms);
}

template <typename V>
void VisitOptions(V& v, BudgetOptions& o) {
  v.Field("frame_budget_ms", o.frame_budget_ms);
  v.Field("degrade_after", o.degrade_after);
  v.Field("recover_after", o.recover_after);
  v.Field("max_level", o.max_level);
}

template <typename V>
void VisitOptions(V& v, DebugOptions& o) {
  v.Field("stall_core_after_frames", o.stall_core_after_frames);
}

template <typename V>
void VisitOptions(V& v, RecordOptions& o) {
  v.Field("dir", o.dir);
  v.Field("max_bytes", o.max_bytes);
  v.Field("min_free_mb", o.min_free_mb);
  v.Field("queue_frames", o.queue_frames);
  v.Field("queue_lines", o.queue_lines);
  v.Field("png_compression", o.png_compression);
}

template <typename V>
void VisitOptions(V& v, EdgePointOptions& o) {
  v.Field("blur_kernel_px", o.blur_kernel_px);
  v.Field("blur_sigma_px", o.blur_sigma_px);
  v.Field("canny_high", o.canny_high);
  v.Field("canny_low_ratio", o.canny_low_ratio);
  v.Field("chain_step_px", o.chain_step_px);
  v.Field("min_chain_length_px", o.min_chain_length_px);
}

template <typename V>
void VisitOptions(V& v, CornerOptions& o) {
  v.Field("max_corners", o.max_corners);
  v.Field("harris_quality", o.harris_quality);
  v.Field("harris_min_distance_px", o.harris_min_distance_px);
  v.Field("harris_block_size_px", o.harris_block_size_px);
  v.Field("harris_k", o.harris_k);
  v.Field("fast_threshold", o.fast_threshold);
}

template <typename V>
void VisitOptions(V& v, KltOptions& o) {
  v.Field("window_px", o.window_px);
  v.Field("max_level", o.max_level);
  v.Field("predicted_max_level", o.predicted_max_level);
  v.Field("max_iterations", o.max_iterations);
  v.Field("epsilon_px", o.epsilon_px);
  v.Field("min_eigen_threshold", o.min_eigen_threshold);
  v.Field("predict_from_poses", o.predict_from_poses);
  v.Field("forward_backward_check", o.forward_backward_check);
  v.Field("forward_backward_max_px", o.forward_backward_max_px);
  v.Field("forward_backward_along_edge_factor", o.forward_backward_along_edge_factor);
}

template <typename V>
void VisitOptions(V& v, TrackFilterOptions& o) {
  v.Field("max_epipolar_distance_px", o.max_epipolar_distance_px);
  v.Field("min_displacement_px", o.min_displacement_px);
  v.Field("min_track_length", o.min_track_length);
  v.Field("max_track_length", o.max_track_length);
  v.Field("min_epipolar_baseline_m", o.min_epipolar_baseline_m);
  v.Field("min_edge_epipolar_angle_deg", o.min_edge_epipolar_angle_deg);
  v.Field("min_track_spacing_px", o.min_track_spacing_px);
  v.Field("border_px", o.border_px);
}

template <typename V>
void VisitOptions(V& v, EstimationOptions& o) {
  v.Field("max_iterations", o.max_iterations);
  v.Field("convergence_step_m", o.convergence_step_m);
  v.Field("max_mean_reprojection_px", o.max_mean_reprojection_px);
  v.Field("max_range_m", o.max_range_m);
  v.Field("min_depth_m", o.min_depth_m);
  v.Field("min_triangulation_angle_deg", o.min_triangulation_angle_deg);
  v.Field("min_baseline_m", o.min_baseline_m);
  v.Field("pixel_sigma_px", o.pixel_sigma_px);
  v.Field("along_edge_sigma_factor", o.along_edge_sigma_factor);
  v.Field("max_position_sigma_m", o.max_position_sigma_m);
  v.Field("weighted_refinement", o.weighted_refinement);
}

template <typename V>
void VisitOptions(V& v, FrontendOptions& o) {
  v.Enum("detector", o.detector, kDetectorNames);
  v.Field("keyframe_period", o.keyframe_period);
  v.Section("edge_points", o.edge_points);
  v.Section("corners", o.corners);
  v.Section("klt", o.klt);
  v.Section("filters", o.filters);
  v.Section("estimation", o.estimation);
  v.Field("max_active_tracks", o.max_active_tracks);
  v.Field("num_threads", o.num_threads);
  v.Field("budget_tracking_share", o.budget_tracking_share);
}

template <typename V>
void VisitOptions(V& v, CarverOptions& o) {
  v.Field("w1", o.w1);
  v.Field("w2", o.w2);
  v.Field("w3", o.w3);
  v.Field("inverse_cone_enabled", o.inverse_cone_enabled);
  v.Field("free_vote_threshold", o.free_vote_threshold);
  v.Field("require_traversal", o.require_traversal);
  v.Field("cone_stop_m", o.cone_stop_m);
  v.Field("bridge_max_cells", o.bridge_max_cells);
  v.Field("body_box_m", o.body_box_m);
  v.Field("body_refresh_m", o.body_refresh_m);
  v.Field("moving_removal_enabled", o.moving_removal_enabled);
  v.Field("moving_min_rays", o.moving_min_rays);
  v.Field("moving_min_cameras", o.moving_min_cameras);
  v.Field("moving_min_beyond_m", o.moving_min_beyond_m);
  v.Field("moving_beyond_ratio", o.moving_beyond_ratio);
  v.Field("moving_pass_angle_deg", o.moving_pass_angle_deg);
  v.Field("moving_max_gap_deg", o.moving_max_gap_deg);
  v.Field("moving_max_level_rays", o.moving_max_level_rays);
  v.Field("moving_max_checks", o.moving_max_checks);
  v.Field("moving_max_removals", o.moving_max_removals);
  v.Field("steiner_step_m", o.steiner_step_m);
  v.Field("steiner_radius_m", o.steiner_radius_m);
  v.Field("max_ray_length_m", o.max_ray_length_m);
  v.Field("max_rays_per_point", o.max_rays_per_point);
  v.Field("shrink_rings", o.shrink_rings);
  v.Field("max_shrink_rings", o.max_shrink_rings);
  v.Field("retirement_enabled", o.retirement_enabled);
  v.Field("retire_distance_m", o.retire_distance_m);
  v.Field("retire_bucket_m", o.retire_bucket_m);
  v.Field("retire_removal_spread", o.retire_removal_spread);
  v.Field("max_points", o.max_points);
  v.Field("max_cells", o.max_cells);
  v.Field("exclude_steiner_triangles", o.exclude_steiner_triangles);
  v.Field("artifact_angle_deg", o.artifact_angle_deg);
}

template <typename V>
void VisitOptions(V& v, DaemonOptions& o) {
  v.Field("state_dir", o.state_dir);
  v.Section("log", o.log);
  v.Section("server", o.server);
  v.Section("snapshots", o.snapshots);
  v.Section("map", o.map);
  v.Section("sources", o.sources);
  v.Section("budget", o.budget);
  v.Section("debug", o.debug);
  v.Section("record", o.record);
  v.Section("frontend", o.frontend);
  v.Section("carving", o.carving);
}

}  // namespace edgecarve
