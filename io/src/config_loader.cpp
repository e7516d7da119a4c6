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

#include "legslam/core/error.hpp"

namespace legslam::io {

namespace detail {
const std::map<std::string, std::string>& embeddedLidarPresets();  // generated from config/lidar/*.yaml
}  // namespace detail

namespace {

/// Walks one YAML mapping, reading known keys and rejecting the rest; errors name "file: key.path".
class Section {
 public:
  Section(const YAML::Node& node, std::string source, std::string path)
      : node_(node), source_(std::move(source)), path_(std::move(path)) {
    if (node_ && !node_.IsNull() && !node_.IsMap()) fail("", "expected a mapping");
  }

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw Error(source_ + ": config key '" + join(key) + "': " + what);
  }

  std::string join(const std::string& key) const { return path_.empty() ? key : (key.empty() ? path_ : path_ + "." + key); }

  Section child(const std::string& key) {
    seen_.insert(key);
    return Section(node_ ? node_[key] : YAML::Node(), source_, join(key));
  }

  template <typename T>
  void get(const std::string& key, T& value) {
    seen_.insert(key);
    if (!node_ || !node_[key]) return;
    if constexpr (std::is_same_v<T, std::string>) {
      if (node_[key].IsNull()) {  // `gnss:` or --set topics.gnss= : no topic
        value.clear();
        return;
      }
    }
    try {
      value = node_[key].as<T>();
    } catch (const YAML::Exception&) {
      fail(key, std::string("expected ") + typeName<T>());
    }
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(value)) fail(key, "expected a finite number");
    }
  }

  void getPositive(const std::string& key, double& value) {
    get(key, value);
    if (!(value > 0)) fail(key, "expected a positive number, got " + std::to_string(value));
  }
  void getNonNegative(const std::string& key, double& value) {
    get(key, value);
    if (value < 0) fail(key, "expected a number >= 0, got " + std::to_string(value));
  }
  void getPositiveInt(const std::string& key, int& value) {
    get(key, value);
    if (value <= 0) fail(key, "expected a positive integer, got " + std::to_string(value));
  }
  void getNonNegativeInt(const std::string& key, int& value) {
    get(key, value);
    if (value < 0) fail(key, "expected an integer >= 0, got " + std::to_string(value));
  }
  void getProbability(const std::string& key, double& value) {
    get(key, value);
    if (value < 0 || value > 1) fail(key, "expected a number in [0, 1]");
  }

  template <int N>
  /// `uncoupled_ok`: a coupling's sigmas, where `.inf` leaves that axis uncoupled.
  void getVector(const std::string& key, Eigen::Matrix<double, N, 1>& value, bool positive, bool uncoupled_ok = false) {
    seen_.insert(key);
    if (!node_ || !node_[key]) return;
    std::vector<double> v;
    try {
      v = node_[key].as<std::vector<double>>();
    } catch (const YAML::Exception&) {
      fail(key, "expected a list of " + std::to_string(N) + " numbers");
    }
    if (static_cast<int>(v.size()) != N) {
      fail(key, "expected a list of " + std::to_string(N) + " numbers, got " + std::to_string(v.size()));
    }
    for (int i = 0; i < N; ++i) {
      const bool uncoupled = uncoupled_ok && v[i] == std::numeric_limits<double>::infinity();
      if ((!std::isfinite(v[i]) && !uncoupled) || (positive && !(v[i] > 0))) {
        fail(key, uncoupled_ok ? "expected positive numbers (.inf: that axis uncoupled)"
                  : positive   ? "expected positive finite numbers"
                               : "expected finite numbers");
      }
      value[i] = v[i];
    }
  }

  void getPose(const std::string& key, Pose3& pose) {
    Section s = child(key);
    Eigen::Vector3d t = pose.t;
    Eigen::Vector3d rpy = rpyFromRotation(pose.R());
    s.getVector<3>("translation", t, false);
    s.getVector<3>("rpy", rpy, false);
    s.done();
    pose = Pose3(quaternionFromRpy(rpy), t);
  }

  bool has(const std::string& key) const { return node_ && node_[key]; }

  /// Every key present must have been read.
  void done() const {
    if (!node_ || !node_.IsMap()) return;
    for (const auto& kv : node_) {
      if (!kv.first.IsScalar()) fail("", "expected key names, found a key that is a list or mapping");
      const std::string key = kv.first.as<std::string>();
      if (!seen_.count(key)) fail(key, "unknown key (see docs/config.md for the schema)");
    }
  }

 private:
  template <typename T>
  static const char* typeName() {
    if constexpr (std::is_same_v<T, bool>) return "true or false";
    else if constexpr (std::is_integral_v<T>) return "an integer";
    else if constexpr (std::is_floating_point_v<T>) return "a number";
    else if constexpr (std::is_same_v<T, std::string>) return "a string";
    else return "a list of strings";
  }

  YAML::Node node_;
  std::string source_, path_;
  std::set<std::string> seen_;
};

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
    s.getPositive("slip_xy_gate", sc.xy_gate);
    s.getNonNegative("slip_xy_fraction", sc.xy_fraction);
    s.getPositive("slip_inflation", sc.inflation);
    s.get("time_offset", e.kinematic.buffer.time_offset);
    s.getPositive("max_gap", e.kinematic.buffer.max_gap);
    s.getPositive("reset_jump", e.kinematic.buffer.reset_jump);
    s.get("source", c.robot.leg_odometry_source);  // FK leg odometry: controller | joints
    if (c.robot.leg_odometry_source != "controller" && c.robot.leg_odometry_source != "joints") {
      s.fail("source", "expected controller or joints, got '" + c.robot.leg_odometry_source + "'");
    }
    if (lidar_climb == "auto" || lidar_climb == "true") e.kinematic.lidar_climb = true;
    else if (lidar_climb == "false") e.kinematic.lidar_climb = false;
    else s.fail("lidar_climb", "expected true, false or auto, got '" + lidar_climb + "'");
    s.done();
  }
  std::string preset;
  top.get("lidar_preset", preset);  // applied by parseConfig; read here so that it counts as known
  top.done();
}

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

namespace {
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
    << "\n  slip_z_gate: " << e.kinematic.slips.z_gate << "\n  slip_imu_gate: " << e.kinematic.slips.imu_gate << "\n  slip_xy_gate: " << e.kinematic.slips.xy_gate
    << "\n  slip_xy_fraction: " << e.kinematic.slips.xy_fraction << "\n  slip_inflation: " << e.kinematic.slips.inflation
    << "\n  time_offset: " << e.kinematic.buffer.time_offset << "\n  max_gap: " << e.kinematic.buffer.max_gap
    << "\n  reset_jump: " << e.kinematic.buffer.reset_jump << "\n  source: " << c.robot.leg_odometry_source << "\n";
  return o.str();
}

}  // namespace legslam::io
