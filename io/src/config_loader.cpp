#include "legslam/io/config_loader.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "config_section.hpp"
#include "legslam/core/error.hpp"

namespace legslam::io {

namespace detail {
const std::map<std::string, std::string>& embeddedLidarPresets();  // generated from config/lidar/*.yaml
}  // namespace detail

/// Unless given, the elevation weights follow the odometry's source: a controller's contact chain random-walks
/// (its height error grows with the distance walked, and a 5 cm prior at every keyframe claims more than it
/// knows after ~25 m), so its priors are loose, and the LiDAR steps keep their own z sigma and a small, nearly
/// constant climb: the LiDAR lane keeps the run's shape, the chain corrects its slow climb and level over
/// the whole run. The FK chain from joints measured better with KinematicConfig's own (tight) defaults.
/// Measured on 32 simulated loops of 50-1400 m, docs/kinematic_lane.md "2026-12-25 (later)".
void useSourceElevationDefaults(RunConfig& c) {
  const KinematicConfig fk;
  const bool joints = c.robot.leg_odometry_source == "joints";
  KinematicConfig& k = c.estimator.kinematic;
  k.elevation_prior_sigma = joints ? fk.elevation_prior_sigma : 0.3;  // m, each keyframe's elevation prior
  k.lidar_climb_sigma = joints ? fk.lidar_climb_sigma : 0.001;        // LiDAR climb bias: start sigma per m...
  k.lidar_climb_walk = joints ? fk.lidar_climb_walk : 0.0001;         // ... its random walk per m per sqrt(m)
  k.lidar_z_sigma = joints ? fk.lidar_z_sigma : 0.0;                  // m added to the LiDAR steps' z sigma
  k.slips.imu_confirm = joints ? fk.slips.imu_confirm : 0.25;          // the IMU's say on a LiDAR-found slip
}

RunConfig::RunConfig() { useSourceElevationDefaults(*this); }

namespace {

using detail::Section;

void readConfig(const YAML::Node& root, const std::string& source, RunConfig& c) {
  Section top(root, source, "");
  {
    Section s = top.child("topics");
    s.get("lidar", c.topics.lidar);
    s.get("imu", c.topics.imu);
    s.get("leg_odometry", c.topics.leg_odometry);
    s.get("joint_states", c.topics.joint_states);
    s.get("foot_contacts", c.topics.foot_contacts);
    s.get("ground_truth", c.topics.ground_truth);
    s.get("gnss", c.topics.gnss);
    s.done();
    if (c.topics.lidar.empty()) s.fail("lidar", "expected a topic name");
    if (c.topics.imu.empty()) s.fail("imu", "expected a topic name");
  }
  {
    Section s = top.child("input");
    s.getPositive("reorder_window", c.input.reorder_window);
    s.getNonNegative("max_scan_lag", c.input.max_scan_lag);
    s.done();
  }
  EstimatorConfig& e = c.estimator;
  {
    Section s = top.child("extrinsics");
    s.getPose("lidar", e.extrinsics.base_lidar);
    s.getPose("imu", e.extrinsics.base_imu);
    s.getVector<3>("gnss", e.extrinsics.base_gnss, false);
    s.done();
  }
  {
    Section s = top.child("lidar");
    std::string pattern = scanPatternName(e.lidar.pattern);
    s.get("scan_pattern", pattern);
    if (pattern == "spinning") e.lidar.pattern = ScanPattern::kSpinning;
    else if (pattern == "non_repetitive") e.lidar.pattern = ScanPattern::kNonRepetitive;
    else s.fail("scan_pattern", "expected spinning (rings: Velodyne, Ouster, Hesai) or non_repetitive (Livox), got '" +
                pattern + "'");
    s.getPositiveInt("rings", e.lidar.rings);
    s.getPositiveInt("columns", e.lidar.columns);
    Eigen::Vector2d fov(e.lidar.vertical_fov_min_deg, e.lidar.vertical_fov_max_deg);
    s.getVector<2>("vertical_fov_deg", fov, false);
    if (!(fov[0] < fov[1])) s.fail("vertical_fov_deg", "expected [min, max] with min < max");
    e.lidar.vertical_fov_min_deg = fov[0];
    e.lidar.vertical_fov_max_deg = fov[1];
    s.getNonNegative("min_range", e.lidar.min_range);
    s.getPositive("max_range", e.lidar.max_range);
    s.getPositive("scan_rate_hz", e.lidar.scan_rate_hz);
    s.done();
    if (e.lidar.min_range >= e.lidar.max_range) s.fail("min_range", "expected min_range < max_range");
  }
  {
    Section s = top.child("imu");
    double rate = 0, gravity = -e.imu.noise.gravity.z();
    s.get("rate_hz", rate);
    s.getPositive("acc_noise", e.imu.noise.acc_noise);
    s.getPositive("gyro_noise", e.imu.noise.gyro_noise);
    s.getPositive("acc_bias_walk", e.imu.noise.acc_bias_walk);
    s.getPositive("gyro_bias_walk", e.imu.noise.gyro_bias_walk);
    s.getPositive("integration_sigma", e.imu.noise.integration_sigma);
    s.getPositive("gravity", gravity);
    if (gravity < 9.0 || gravity > 10.5) s.fail("gravity", "expected a value near 9.81 (m/s^2)");
    e.imu.noise.gravity = Eigen::Vector3d(0, 0, -gravity);
    s.get("use_orientation", e.imu.use_orientation);
    s.getPositive("init_window", e.imu.init_window);
    s.getNonNegative("standstill_init_max", e.imu.standstill_init_max);
    s.getPositive("max_gap", e.imu.max_gap);
    s.getPositive("gap_noise_scale", e.imu.gap_noise_scale);
    s.getPositive("bias_prior_acc_sigma", e.imu.bias_prior_acc_sigma);
    s.getPositive("bias_prior_gyro_sigma", e.imu.bias_prior_gyro_sigma);
    s.done();
  }
  {
    Section s = top.child("robot");
    s.get("urdf", c.robot.urdf);
    s.get("foot_links", c.robot.foot_links);
    // FK leg odometry (kinematic.source: joints)
    s.get("base_link", c.robot.base_link);
    s.get("joint_names", c.robot.joint_names);
    s.get("contact_flags", c.robot.contact_flags);
    s.get("contact_from_effort", c.robot.contact_from_effort);
    KinematicOdometryConfig& fk = c.robot.fk;
    s.getPositive("contact_make_force", fk.contact.make_force);
    s.getNonNegative("contact_break_force", fk.contact.break_force);
    if (fk.contact.break_force > fk.contact.make_force) s.fail("contact_break_force", "expected <= contact_make_force");
    s.getNonNegative("contact_time", fk.contact.make_time);
    fk.contact.break_time = fk.contact.make_time;
    s.getPositive("slip_velocity", fk.slip_velocity);
    s.getNonNegative("tilt_gain", fk.tilt_gain);
    s.get("start_gyro_bias", fk.start_gyro_bias);
    s.get("estimator_imu_bias", c.robot.estimator_imu_bias);
    s.done();
    if (!c.robot.urdf.empty() && !source.empty()) {
      const std::filesystem::path p(c.robot.urdf);
      if (p.is_relative()) c.robot.urdf = (std::filesystem::path(source).parent_path() / p).string();
    }
  }
  {
    Section s = top.child("features");
    std::string method = featureMethodName(e.features.method);
    s.get("extractor", method);
    if (method == "auto") e.features.method = FeatureMethod::kAuto;
    else if (method == "rings") e.features.method = FeatureMethod::kRings;
    else if (method == "points") e.features.method = FeatureMethod::kPoints;
    else s.fail("extractor", "expected auto, rings or points, got '" + method + "'");
    s.getNonNegativeInt("max_points", e.features.max_points);
    s.getPositiveInt("curvature_half_window", e.features.curvature_half_window);
    s.getPositive("edge_threshold", e.features.edge_threshold);
    s.getPositive("surf_threshold", e.features.surf_threshold);
    s.getPositiveInt("sectors_per_ring", e.features.sectors_per_ring);
    s.getPositiveInt("edges_per_sector", e.features.edges_per_sector);
    s.getPositive("occlusion_depth_jump", e.features.occlusion_depth_jump);
    s.getPositive("parallel_beam_ratio", e.features.parallel_beam_ratio);
    s.getPositive("edge_leaf", e.features.edge_leaf);
    s.getPositive("surf_leaf", e.features.surf_leaf);
    s.done();
  }
  {
    Section s = top.child("matcher");
    s.getPositiveInt("max_iterations", e.matcher.max_iterations);
    s.getPositiveInt("knn", e.matcher.knn);
    if (e.matcher.knn < 3 || e.matcher.knn > 16) s.fail("knn", "expected an integer in [3, 16]");
    s.getPositive("max_neighbor_dist", e.matcher.max_neighbor_dist);
    s.getPositive("plane_max_residual", e.matcher.plane_fit.max_residual);
    s.getPositive("robust_scale", e.matcher.robust_scale);
    s.getPositive("max_residual", e.matcher.max_residual);
    s.getPositive("degeneracy_threshold", e.matcher.degeneracy_threshold);
    s.getNonNegativeInt("min_edges", e.matcher.min_edges);
    s.getPositiveInt("min_planes", e.matcher.min_planes);
    s.getPositiveInt("threads", e.matcher.threads);
    s.getPositive("confirm_factor", e.matcher.confirm_factor);
    if (e.matcher.confirm_factor < 1.0) s.fail("confirm_factor", "expected a number >= 1");
    s.get("reuse_neighbours", e.matcher.reuse_neighbours);
    s.getPositiveInt("steps_per_association", e.matcher.steps_per_association);
    s.get("use_map_surfels", e.matcher.use_map_surfels);
    s.done();
  }
  {
    Section s = top.child("keyframes");
    s.getPositive("distance", e.keyframes.distance);
    s.getPositive("angle", e.keyframes.angle);
    s.getPositive("max_interval", e.keyframes.max_interval);
    s.done();
  }
  {
    Section s = top.child("mapping");
    s.getPositive("radius", e.map.radius);
    s.getPositive("keyframe_density", e.map.keyframe_density);
    s.getNonNegative("recent_time", e.map.recent_time);
    s.getPositive("edge_leaf", e.map.edge_leaf);
    s.getPositive("surf_leaf", e.map.surf_leaf);
    s.getPositive("map_leaf", e.map.map_leaf);
    s.getNonNegative("retire_after", e.map.retirement.settle_time);
    s.getPositive("retire_pass_gap", e.map.retirement.pass_gap);
    s.getPositiveInt("retire_pass_keyframes", e.map.retirement.pass_keyframes);
    s.done();
  }
  {
    Section s = top.child("lidar_odometry");
    s.getVector<6>("sigmas", e.lidar_odometry.sigmas, true);
    s.getPositive("degenerate_inflation", e.lidar_odometry.degenerate_inflation);
    s.get("max_degenerate_directions", e.lidar_odometry.max_degenerate_directions);
    if (e.lidar_odometry.max_degenerate_directions < 0 || e.lidar_odometry.max_degenerate_directions > 6) {
      s.fail("max_degenerate_directions", "expected an integer in [0, 6]");
    }
    s.getPositive("max_speed", e.lidar_odometry.max_speed);
    s.getPositive("max_correction", e.lidar_odometry.max_correction);
    LidarTrackingConfig& t = e.lidar_odometry.tracking;
    s.get("imu_prior", t.imu_prior);
    s.getPositive("point_sigma", t.point_sigma);
    s.getPositive("prior_rot_rate", t.prior_rot_rate);
    s.getPositive("prior_trans_rate", t.prior_trans_rate);
    s.get("information_weighted", t.information_weighted);
    s.getPositive("map_max_sigma_rot", t.map_max_sigma_rot);
    s.getPositive("map_max_sigma_trans", t.map_max_sigma_trans);
    s.getPositive("max_innovation", t.max_innovation);
    s.getPositive("lost_after_s", t.lost_after_s);
    s.getPositive("gap_rot_rate", t.gap_rot_rate);
    s.getPositive("gap_trans_rate", t.gap_trans_rate);
    s.done();
  }
  {
    Section s = top.child("gnss");
    GnssConfig& g = e.gnss;
    s.getPositive("max_covariance", g.max_covariance);
    s.getNonNegative("min_distance", g.min_distance);
    s.getPositive("max_time_diff", g.max_time_diff);
    s.get("use_elevation", g.use_elevation);
    s.getPositive("default_sigma", g.default_sigma);
    s.getPositive("align_distance", g.align_distance);
    s.done();
  }
  {
    Section s = top.child("loop_closure");
    LoopClosureConfig& l = e.loop;
    s.get("enabled", l.enabled);
    s.getPositive("search_radius", l.search_radius);
    s.getPositive("min_time_gap", l.min_time_gap);
    s.getPositiveInt("submap_keyframes", l.submap_keyframes);
    s.getNonNegative("min_interval", l.min_interval);
    s.getPositive("max_rmse", l.max_rmse);
    s.getPositive("coarse_search", l.coarse_search);
    s.getPositive("gate_min", l.gate_min);
    s.getPositive("gate_fraction", l.gate_fraction);
    s.getNonNegative("attempt_interval", l.attempt_interval);
    s.getNonNegative("ambiguity_shift", l.ambiguity_shift);  // 0 = no ambiguity test
    s.getPositive("ambiguity_reach", l.ambiguity_reach);
    s.getPositive("ambiguity_ratio", l.ambiguity_ratio);
    s.getPositiveInt("ambiguity_min_support", l.ambiguity_min_support);
    s.getPositive("inlier_distance", l.inlier_distance);
    s.getNonNegative("consistency_window", l.consistency_window);  // 0 = no pairwise consistency test
    s.getPositive("consistency_trans", l.consistency_trans);
    s.getPositive("consistency_rot", l.consistency_rot);
    s.getVector<6>("sigmas", l.sigmas, true);
    s.getPositive("robust_scale", l.robust_scale);
    s.done();
  }
  {
    Section s = top.child("revisit");
    RevisitConfig& r = e.revisit;
    s.get("enabled", r.enabled);
    s.getPositive("search_radius", r.search_radius);
    s.getNonNegative("min_path_gap", r.min_path_gap);
    s.getPositive("consistency_trans", r.consistency_trans);
    s.getPositive("consistency_rot", r.consistency_rot);
    s.getPositiveInt("max_keyframe_gap", r.max_keyframe_gap);
    s.getPositive("tracking_gate", r.tracking_gate);
    s.getPositiveInt("reverify_every", r.reverify_every);
    s.getVector<6>("sigmas", r.sigmas, true);
    s.getPositive("robust_scale", r.robust_scale);
    s.done();
  }
  {
    Section s = top.child("smoother");
    s.getPositiveInt("window_keyframes", e.smoother.window_keyframes);
    s.getPositiveInt("window_iterations", e.smoother.window_iterations);
    s.getPositiveInt("final_iterations", e.smoother.final_iterations);
    s.get("final_batch", e.smoother.final_batch);
    s.get("full_every_keyframes", e.smoother.full_every_keyframes);
    if (e.smoother.full_every_keyframes < 0) s.fail("full_every_keyframes", "expected an integer >= 0 (0 = never)");
    s.getPositiveInt("full_iterations", e.smoother.full_iterations);
    s.getPositiveInt("threads", e.smoother.threads);
    s.get("marginalize", e.smoother.marginalize);
    s.done();
  }
  {
    Section s = top.child("kinematic");
    s.get("source", c.robot.leg_odometry_source);  // FK leg odometry: controller | joints
    if (c.robot.leg_odometry_source != "controller" && c.robot.leg_odometry_source != "joints") {
      s.fail("source", "expected controller or joints, got '" + c.robot.leg_odometry_source + "'");
    }
    useSourceElevationDefaults(c);  // the keys below win
    std::string mode = toString(e.kinematic.mode);
    s.get("mode", mode);
    try {
      e.kinematic.mode = fusionModeFromString(mode);
    } catch (const Error&) {
      s.fail("mode", "expected off, serial or parallel, got '" + mode + "'");
    }
    std::string frame = e.kinematic.coupling_frame == CouplingFrame::kBody ? "body" : "world";
    s.get("coupling_frame", frame);
    if (frame == "body") e.kinematic.coupling_frame = CouplingFrame::kBody;
    else if (frame == "world") e.kinematic.coupling_frame = CouplingFrame::kWorld;
    else s.fail("coupling_frame", "expected body or world, got '" + frame + "'");
    if (s.has("coupling_sigmas")) {  // one set for both frames
      s.getVector<6>("coupling_sigmas", e.kinematic.body_coupling_sigmas, true, true);
      e.kinematic.world_coupling_sigmas = e.kinematic.body_coupling_sigmas;
    } else {
      s.getVector<6>("coupling_sigmas", e.kinematic.body_coupling_sigmas, true, true);  // marks the key as known
    }
    s.getVector<6>("body_coupling_sigmas", e.kinematic.body_coupling_sigmas, true, true);
    s.getVector<6>("world_coupling_sigmas", e.kinematic.world_coupling_sigmas, true, true);
    s.getVector<6>("odometry_sigmas", e.kinematic.odometry_sigmas, true);
    s.getVector<6>("symmetric_coupling_sigmas", e.kinematic.symmetric_coupling_sigmas, true);
    s.getVector<6>("min_step_sigmas", e.kinematic.min_step_sigmas, true);
    s.get("elevation_priors", e.kinematic.elevation_priors);
    s.getNonNegative("lidar_z_sigma", e.kinematic.lidar_z_sigma);
    // true, false or auto (the default, now on for both odometry sources: the IMU slip check catches the slips
    // the climb state would otherwise let pile up; before it, auto meant on for the joints only).
    std::string lidar_climb = "auto";
    s.get("lidar_climb", lidar_climb);
    s.getPositive("lidar_climb_sigma", e.kinematic.lidar_climb_sigma);
    s.getPositive("lidar_climb_walk", e.kinematic.lidar_climb_walk);
    s.get("loop_corrects_chain", e.kinematic.loop_corrects_chain);
    s.getPositive("elevation_prior_sigma", e.kinematic.elevation_prior_sigma);
    OdometryTiltConfig& tc = e.kinematic.tilt;
    s.get("tilt_estimate", tc.estimate);
    s.getPositive("tilt_window_s", tc.window_s);
    s.getPositive("tilt_max_sigma_deg", tc.max_sigma_deg);
    s.getNonNegative("tilt_min_deg", tc.min_tilt_deg);
    s.getPositive("tilt_max_sample_deg", tc.max_sample_deg);
    s.getPositive("tilt_prior_sigma_deg", tc.prior_sigma_deg);
    SlipDetectionConfig& sc = e.kinematic.slips;
    s.get("slip_detect", sc.enabled);
    s.getPositive("slip_z_gate", sc.z_gate);
    s.getNonNegative("slip_imu_gate", sc.imu_gate);
    s.getNonNegative("slip_imu_confirm", sc.imu_confirm);
    s.getPositive("slip_xy_gate", sc.xy_gate);
    s.getNonNegative("slip_xy_fraction", sc.xy_fraction);
    s.getPositive("slip_inflation", sc.inflation);
    s.get("time_offset", e.kinematic.buffer.time_offset);
    s.getPositive("max_gap", e.kinematic.buffer.max_gap);
    s.getPositive("reset_jump", e.kinematic.buffer.reset_jump);
    if (lidar_climb == "auto" || lidar_climb == "true") e.kinematic.lidar_climb = true;
    else if (lidar_climb == "false") e.kinematic.lidar_climb = false;
    else s.fail("lidar_climb", "expected true, false or auto, got '" + lidar_climb + "'");
    s.done();
  }
  std::string preset;
  top.get("lidar_preset", preset);  // applied by parseConfig; read here so that it counts as known
  top.done();
}

/// `over` laid on `base`: mappings merge key by key, anything else in `over` replaces what `base` has.
YAML::Node merged(const YAML::Node& base, const YAML::Node& over) {
  if (!base || !base.IsMap() || !over.IsMap()) return YAML::Clone(over);
  YAML::Node out = YAML::Clone(base);
  for (const auto& kv : over) {
    const std::string key = kv.first.as<std::string>();
    out[key] = merged(out[key], kv.second);
  }
  return out;
}

/// The config with its lidar_preset's sections underneath it (the file's own keys win).
YAML::Node withLidarPreset(const YAML::Node& root, const std::string& source) {
  if (!root || !root.IsMap() || !root["lidar_preset"]) return root;
  std::string name;
  try {
    name = root["lidar_preset"].as<std::string>();
  } catch (const YAML::Exception&) {
  }
  const auto& presets = detail::embeddedLidarPresets();
  const auto it = presets.find(name);
  if (it == presets.end()) {
    std::string names;
    for (const auto& [n, text] : presets) names += (names.empty() ? "" : ", ") + n;
    throw Error(source + ": config key 'lidar_preset': expected one of " + names + " (config/lidar/), got '" + name +
                "'");
  }
  return merged(YAML::Load(it->second), root);
}

}  // namespace

std::vector<std::string> lidarPresetNames() {
  std::vector<std::string> names;
  for (const auto& [name, text] : detail::embeddedLidarPresets()) names.push_back(name);
  return names;
}

RunConfig parseConfig(const std::string& yaml_text, const std::string& source,
                      const std::vector<std::string>& overrides) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& ex) {
    throw Error(source + ": not valid YAML: " + ex.what());
  }
  root = withLidarPreset(root, source);
  for (const std::string& o : overrides) {
    const auto eq = o.find('=');
    const auto dot = o.find('.');
    if (eq == std::string::npos || dot == std::string::npos || dot > eq) {
      throw Error("--set '" + o + "': expected section.key=value");
    }
    const std::string section = o.substr(0, dot), key = o.substr(dot + 1, eq - dot - 1);
    YAML::Node value;
    try {
      value = YAML::Load(o.substr(eq + 1));
    } catch (const YAML::Exception& ex) {
      throw Error("--set '" + o + "': value is not valid YAML");
    }
    if (!root || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
    root[section][key] = value;
  }
  RunConfig c;
  c.source = source;
  if (root && !root.IsNull()) {
    if (!root.IsMap()) throw Error(source + ": expected a YAML mapping of sections (topics, lidar, imu, ...)");
    try {
      readConfig(root, source, c);
    } catch (const YAML::Exception& ex) {  // anything the key-by-key checks did not name
      throw Error(source + ": " + ex.what());
    }
  }
  return c;
}

RunConfig loadConfig(const std::string& path, const std::vector<std::string>& overrides) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open config file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parseConfig(ss.str(), path, overrides);
}

}  // namespace legslam::io
