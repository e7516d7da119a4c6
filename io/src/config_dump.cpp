// The resolved configuration written back as YAML (`legslam config`, the run's config.yaml): every key
// config_loader.cpp reads, so that a dump reads back to the same configuration.
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>

#include "legslam/io/config_loader.hpp"

namespace legslam::io {

namespace {

std::string listOf(const Eigen::VectorXd& v) {
  std::ostringstream o;
  o.precision(10);
  o << "[";
  for (int i = 0; i < v.size(); ++i) {
    o << (i ? ", " : "");
    if (std::isinf(v[i])) o << (v[i] > 0 ? ".inf" : "-.inf");  // YAML's spelling, so that the dump reads back
    else o << v[i];
  }
  o << "]";
  return o.str();
}

std::string poseYaml(const Pose3& p) {
  return "{translation: " + listOf(p.t) + ", rpy: " + listOf(rpyFromRotation(p.R())) + "}";
}

/// A YAML double-quoted scalar that reads back as `s` (quotes, backslashes and control characters escaped).
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    const auto u = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (u < 0x20 || u == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\x%02x", u);
      out += buf;
    } else {
      out += ch;
    }
  }
  return out + "\"";
}
}  // namespace

std::string dumpConfig(const RunConfig& c) {
  const EstimatorConfig& e = c.estimator;
  std::ostringstream o;
  o.precision(10);
  o << "topics:\n  lidar: " << quoted(c.topics.lidar) << "\n  imu: " << quoted(c.topics.imu)
    << "\n  leg_odometry: " << quoted(c.topics.leg_odometry) << "\n  joint_states: " << quoted(c.topics.joint_states)
    << "\n  foot_contacts: " << quoted(c.topics.foot_contacts) << "\n  ground_truth: " << quoted(c.topics.ground_truth)
    << "\n  gnss: " << quoted(c.topics.gnss)
    << "\n";
  o << "input:\n  reorder_window: " << c.input.reorder_window << "\n  max_scan_lag: " << c.input.max_scan_lag << "\n";
  o << "extrinsics:\n  lidar: " << poseYaml(e.extrinsics.base_lidar) << "\n  imu: " << poseYaml(e.extrinsics.base_imu)
    << "\n  gnss: " << listOf(e.extrinsics.base_gnss) << "  # antenna in the base frame, m\n";
  o << "lidar:\n  scan_pattern: " << scanPatternName(e.lidar.pattern) << "\n  rings: " << e.lidar.rings << "\n  columns: " << e.lidar.columns << "\n  vertical_fov_deg: ["
    << e.lidar.vertical_fov_min_deg << ", " << e.lidar.vertical_fov_max_deg << "]\n  min_range: " << e.lidar.min_range
    << "\n  max_range: " << e.lidar.max_range << "\n  scan_rate_hz: " << e.lidar.scan_rate_hz << "\n";
  o << "imu:\n  acc_noise: " << e.imu.noise.acc_noise << "\n  gyro_noise: " << e.imu.noise.gyro_noise
    << "\n  acc_bias_walk: " << e.imu.noise.acc_bias_walk << "\n  gyro_bias_walk: " << e.imu.noise.gyro_bias_walk
    << "\n  integration_sigma: " << e.imu.noise.integration_sigma << "\n  gravity: " << -e.imu.noise.gravity.z()
    << "\n  use_orientation: " << (e.imu.use_orientation ? "true" : "false") << "\n  init_window: " << e.imu.init_window
    << "\n  standstill_init_max: " << e.imu.standstill_init_max
    << "\n  max_gap: " << e.imu.max_gap << "\n  gap_noise_scale: " << e.imu.gap_noise_scale
    << "\n  bias_prior_acc_sigma: " << e.imu.bias_prior_acc_sigma
    << "\n  bias_prior_gyro_sigma: " << e.imu.bias_prior_gyro_sigma << "\n";
  o << "robot:\n  urdf: " << quoted(c.robot.urdf) << "\n  foot_links: [";
  for (size_t i = 0; i < c.robot.foot_links.size(); ++i) o << (i ? ", " : "") << quoted(c.robot.foot_links[i]);
  o << "]\n";
  // FK leg odometry keys
  o << "  base_link: " << quoted(c.robot.base_link) << "\n  joint_names: [";
  for (size_t i = 0; i < c.robot.joint_names.size(); ++i) o << (i ? ", " : "") << quoted(c.robot.joint_names[i]);
  o << "]\n  contact_flags: " << (c.robot.contact_flags ? "true" : "false")
    << "\n  contact_from_effort: " << (c.robot.contact_from_effort ? "true" : "false")
    << "\n  contact_make_force: " << c.robot.fk.contact.make_force
    << "\n  contact_break_force: " << c.robot.fk.contact.break_force
    << "\n  contact_time: " << c.robot.fk.contact.make_time << "\n  slip_velocity: " << c.robot.fk.slip_velocity
    << "\n  tilt_gain: " << c.robot.fk.tilt_gain
    << "\n  start_gyro_bias: " << (c.robot.fk.start_gyro_bias ? "true" : "false")
    << "\n  estimator_imu_bias: " << (c.robot.estimator_imu_bias ? "true" : "false") << "\n";
  o << "features:\n  extractor: " << featureMethodName(e.features.method) << "\n  max_points: " << e.features.max_points << "\n  curvature_half_window: " << e.features.curvature_half_window
    << "\n  edge_threshold: " << e.features.edge_threshold << "\n  surf_threshold: " << e.features.surf_threshold
    << "\n  sectors_per_ring: " << e.features.sectors_per_ring << "\n  edges_per_sector: " << e.features.edges_per_sector
    << "\n  occlusion_depth_jump: " << e.features.occlusion_depth_jump
    << "\n  parallel_beam_ratio: " << e.features.parallel_beam_ratio << "\n  edge_leaf: " << e.features.edge_leaf
    << "\n  surf_leaf: " << e.features.surf_leaf << "\n";
  o << "matcher:\n  max_iterations: " << e.matcher.max_iterations << "\n  knn: " << e.matcher.knn
    << "\n  max_neighbor_dist: " << e.matcher.max_neighbor_dist << "\n  plane_max_residual: "
    << e.matcher.plane_fit.max_residual << "\n  robust_scale: " << e.matcher.robust_scale
    << "\n  max_residual: " << e.matcher.max_residual << "\n  degeneracy_threshold: " << e.matcher.degeneracy_threshold
    << "\n  min_edges: " << e.matcher.min_edges << "\n  min_planes: " << e.matcher.min_planes
    << "\n  threads: " << e.matcher.threads << "\n  confirm_factor: " << e.matcher.confirm_factor
    << "\n  reuse_neighbours: " << (e.matcher.reuse_neighbours ? "true" : "false")
    << "\n  steps_per_association: " << e.matcher.steps_per_association
    << "\n  use_map_surfels: " << (e.matcher.use_map_surfels ? "true" : "false") << "\n";
  o << "keyframes:\n  distance: " << e.keyframes.distance << "\n  angle: " << e.keyframes.angle
    << "\n  max_interval: " << e.keyframes.max_interval << "\n";
  o << "mapping:\n  radius: " << e.map.radius << "\n  keyframe_density: " << e.map.keyframe_density
    << "\n  recent_time: " << e.map.recent_time << "\n  edge_leaf: " << e.map.edge_leaf
    << "\n  surf_leaf: " << e.map.surf_leaf << "\n  map_leaf: " << e.map.map_leaf
    << "\n  retire_after: " << e.map.retirement.settle_time
    << "\n  retire_pass_gap: " << e.map.retirement.pass_gap
    << "\n  retire_pass_keyframes: " << e.map.retirement.pass_keyframes << "\n";
  o << "lidar_odometry:\n  sigmas: " << listOf(e.lidar_odometry.sigmas)
    << "\n  degenerate_inflation: " << e.lidar_odometry.degenerate_inflation
    << "\n  max_degenerate_directions: " << e.lidar_odometry.max_degenerate_directions
    << "\n  max_speed: " << e.lidar_odometry.max_speed << "\n  max_correction: " << e.lidar_odometry.max_correction;
  const LidarTrackingConfig& t = e.lidar_odometry.tracking;
  o << "\n  imu_prior: " << (t.imu_prior ? "true" : "false") << "\n  point_sigma: " << t.point_sigma
    << "\n  prior_rot_rate: " << t.prior_rot_rate << "\n  prior_trans_rate: " << t.prior_trans_rate
    << "\n  information_weighted: " << (t.information_weighted ? "true" : "false")
    << "\n  map_max_sigma_rot: " << t.map_max_sigma_rot << "\n  map_max_sigma_trans: " << t.map_max_sigma_trans
    << "\n  max_innovation: " << t.max_innovation << "\n  lost_after_s: " << t.lost_after_s
    << "\n  gap_rot_rate: " << t.gap_rot_rate << "\n  gap_trans_rate: " << t.gap_trans_rate << "\n";
  o << "gnss:\n  max_covariance: " << e.gnss.max_covariance << "\n  min_distance: " << e.gnss.min_distance
    << "\n  max_time_diff: " << e.gnss.max_time_diff << "\n  use_elevation: " << (e.gnss.use_elevation ? "true" : "false")
    << "\n  default_sigma: " << e.gnss.default_sigma << "\n  align_distance: " << e.gnss.align_distance << "\n";
  o << "loop_closure:\n  enabled: " << (e.loop.enabled ? "true" : "false")
    << "\n  search_radius: " << e.loop.search_radius << "\n  min_time_gap: " << e.loop.min_time_gap
    << "\n  submap_keyframes: " << e.loop.submap_keyframes << "\n  min_interval: " << e.loop.min_interval
    << "\n  max_rmse: " << e.loop.max_rmse << "\n  coarse_search: " << e.loop.coarse_search
    << "\n  gate_min: " << e.loop.gate_min << "\n  gate_fraction: " << e.loop.gate_fraction
    << "\n  attempt_interval: " << e.loop.attempt_interval << "\n  ambiguity_shift: " << e.loop.ambiguity_shift
    << "\n  ambiguity_reach: " << e.loop.ambiguity_reach << "\n  ambiguity_ratio: " << e.loop.ambiguity_ratio
    << "\n  ambiguity_min_support: " << e.loop.ambiguity_min_support
    << "\n  inlier_distance: " << e.loop.inlier_distance << "\n  consistency_window: " << e.loop.consistency_window
    << "\n  consistency_trans: " << e.loop.consistency_trans << "\n  consistency_rot: " << e.loop.consistency_rot
    << "\n  sigmas: " << listOf(e.loop.sigmas) << "\n  robust_scale: " << e.loop.robust_scale << "\n";
  const RevisitConfig& rv = e.revisit;
  o << "revisit:\n  enabled: " << (rv.enabled ? "true" : "false") << "\n  search_radius: " << rv.search_radius
    << "\n  min_path_gap: " << rv.min_path_gap << "\n  consistency_trans: " << rv.consistency_trans
    << "\n  consistency_rot: " << rv.consistency_rot << "\n  max_keyframe_gap: " << rv.max_keyframe_gap
    << "\n  tracking_gate: " << rv.tracking_gate << "\n  reverify_every: " << rv.reverify_every
    << "\n  sigmas: " << listOf(rv.sigmas) << "\n  robust_scale: " << rv.robust_scale << "\n";
  o << "smoother:\n  window_keyframes: " << e.smoother.window_keyframes
    << "\n  window_iterations: " << e.smoother.window_iterations
    << "\n  final_iterations: " << e.smoother.final_iterations
    << "\n  final_batch: " << (e.smoother.final_batch ? "true" : "false")
    << "\n  full_every_keyframes: " << e.smoother.full_every_keyframes
    << "\n  full_iterations: " << e.smoother.full_iterations << "\n  threads: " << e.smoother.threads
    << "\n  marginalize: " << (e.smoother.marginalize ? "true" : "false")
    << "\n";
  o << "kinematic:\n  mode: " << toString(e.kinematic.mode) << "\n  coupling_frame: "
    << (e.kinematic.coupling_frame == CouplingFrame::kBody ? "body" : "world")
    << "\n  body_coupling_sigmas: " << listOf(e.kinematic.body_coupling_sigmas)
    << "\n  world_coupling_sigmas: " << listOf(e.kinematic.world_coupling_sigmas)
    << "\n  odometry_sigmas: " << listOf(e.kinematic.odometry_sigmas)
    << "\n  symmetric_coupling_sigmas: " << listOf(e.kinematic.symmetric_coupling_sigmas)
    << "\n  min_step_sigmas: " << listOf(e.kinematic.min_step_sigmas)
    << "\n  lidar_z_sigma: " << e.kinematic.lidar_z_sigma
    << "\n  lidar_climb: " << (e.kinematic.lidar_climb ? "true" : "false")
    << "\n  lidar_climb_sigma: " << e.kinematic.lidar_climb_sigma
    << "\n  lidar_climb_walk: " << e.kinematic.lidar_climb_walk
    << "\n  loop_corrects_chain: " << (e.kinematic.loop_corrects_chain ? "true" : "false")
    << "\n  elevation_priors: " << (e.kinematic.elevation_priors ? "true" : "false")
    << "\n  elevation_prior_sigma: " << e.kinematic.elevation_prior_sigma
    << "\n  tilt_estimate: " << (e.kinematic.tilt.estimate ? "true" : "false")
    << "\n  tilt_window_s: " << e.kinematic.tilt.window_s << "\n  tilt_max_sample_deg: " << e.kinematic.tilt.max_sample_deg
    << "\n  tilt_max_sigma_deg: " << e.kinematic.tilt.max_sigma_deg << "\n  tilt_min_deg: " << e.kinematic.tilt.min_tilt_deg
    << "\n  tilt_prior_sigma_deg: " << e.kinematic.tilt.prior_sigma_deg
    << "\n  slip_detect: " << (e.kinematic.slips.enabled ? "true" : "false")
    << "\n  slip_z_gate: " << e.kinematic.slips.z_gate << "\n  slip_imu_gate: " << e.kinematic.slips.imu_gate
    << "\n  slip_imu_confirm: " << e.kinematic.slips.imu_confirm << "\n  slip_xy_gate: " << e.kinematic.slips.xy_gate
    << "\n  slip_xy_fraction: " << e.kinematic.slips.xy_fraction << "\n  slip_inflation: " << e.kinematic.slips.inflation
    << "\n  time_offset: " << e.kinematic.buffer.time_offset << "\n  max_gap: " << e.kinematic.buffer.max_gap
    << "\n  reset_jump: " << e.kinematic.buffer.reset_jump << "\n  source: " << c.robot.leg_odometry_source << "\n";
  return o.str();
}

}  // namespace legslam::io
