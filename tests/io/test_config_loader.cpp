// YAML config: defaults, key-by-key mapping, unknown keys and bad values named in the error.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "legslam/core/error.hpp"
#include "legslam/io/config_loader.hpp"

namespace legslam::io {
namespace {

std::string errorOf(const std::string& yaml) {
  try {
    parseConfig(yaml, "test.yaml");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ConfigLoader, EmptyFileGivesDefaults) {
  const RunConfig c = parseConfig("", "empty.yaml");
  EXPECT_EQ(c.estimator.keyframes.distance, 1.0);
  EXPECT_EQ(c.estimator.kinematic.mode, FusionMode::kParallel);
  EXPECT_EQ(c.topics.lidar, "/points_raw");
}

TEST(ConfigLoader, ElevationWeightsFollowTheOdometrySourceUnlessGiven) {
  // A controller's contact chain random-walks: loose priors under the LiDAR lane's own z and a small, nearly
  // constant climb; the FK chain from joints keeps KinematicConfig's tight ones (docs/kinematic_lane.md).
  const KinematicConfig fk;
  for (const RunConfig& controller : {parseConfig("", "test"), RunConfig{}}) {
    const KinematicConfig& k = controller.estimator.kinematic;
    EXPECT_DOUBLE_EQ(k.elevation_prior_sigma, 0.3);
    EXPECT_DOUBLE_EQ(k.lidar_climb_sigma, 0.001);
    EXPECT_DOUBLE_EQ(k.lidar_climb_walk, 0.0001);
    EXPECT_DOUBLE_EQ(k.lidar_z_sigma, 0.0);
  }
  // The source's defaults apply wherever in the section the source is given; the keys given win.
  const RunConfig joints = parseConfig("kinematic: {lidar_z_sigma: 0.01, source: joints}", "test");
  EXPECT_DOUBLE_EQ(joints.estimator.kinematic.elevation_prior_sigma, fk.elevation_prior_sigma);
  EXPECT_DOUBLE_EQ(joints.estimator.kinematic.lidar_climb_sigma, fk.lidar_climb_sigma);
  EXPECT_DOUBLE_EQ(joints.estimator.kinematic.lidar_climb_walk, fk.lidar_climb_walk);
  EXPECT_DOUBLE_EQ(joints.estimator.kinematic.lidar_z_sigma, 0.01);
  const RunConfig given = parseConfig("kinematic: {elevation_prior_sigma: 0.1}", "test", {"kinematic.lidar_climb_walk=0.002"});
  EXPECT_DOUBLE_EQ(given.estimator.kinematic.elevation_prior_sigma, 0.1);
  EXPECT_DOUBLE_EQ(given.estimator.kinematic.lidar_climb_walk, 0.002);
  EXPECT_DOUBLE_EQ(given.estimator.kinematic.lidar_climb_sigma, 0.001);
}

TEST(ConfigLoader, ReadsNestedKeysAndExtrinsics) {
  const RunConfig c = parseConfig(R"(
topics: {lidar: /velodyne_points, imu: /imu, leg_odometry: /odom}
extrinsics:
  lidar: {translation: [0.1, 0.0, 0.3], rpy: [0.0, 0.0, 1.5707963267948966]}
lidar: {rings: 32, vertical_fov_deg: [-30.0, 10.0]}
kinematic: {mode: serial, coupling_frame: world, coupling_sigmas: [1, 1, 1, 5, 5, 0.01]}
keyframes: {distance: 0.5}
)",
                                  "t.yaml");
  EXPECT_EQ(c.topics.lidar, "/velodyne_points");
  EXPECT_EQ(c.topics.leg_odometry, "/odom");
  EXPECT_EQ(c.estimator.lidar.rings, 32);
  EXPECT_EQ(c.estimator.lidar.vertical_fov_min_deg, -30.0);
  EXPECT_EQ(c.estimator.kinematic.mode, FusionMode::kSerial);
  EXPECT_EQ(c.estimator.kinematic.coupling_frame, CouplingFrame::kWorld);
  EXPECT_DOUBLE_EQ(c.estimator.kinematic.couplingSigmas()[5], 0.01);
  EXPECT_DOUBLE_EQ(c.estimator.kinematic.body_coupling_sigmas[5], 0.01);
  EXPECT_DOUBLE_EQ(c.estimator.keyframes.distance, 0.5);
  EXPECT_TRUE(c.estimator.revisit.enabled) << "revisits are on by default";
  const Pose3& T = c.estimator.extrinsics.base_lidar;
  EXPECT_NEAR((T * Eigen::Vector3d(1, 0, 0) - Eigen::Vector3d(0.1, 1.0, 0.3)).norm(), 0.0, 1e-12);
}

TEST(ConfigLoader, DumpRoundTrips) {
  RunConfig c = parseConfig("kinematic: {mode: off, elevation_prior_sigma: 0.2}\nmapping: {radius: 30}\n"
                            "revisit: {enabled: false, min_path_gap: 80, tracking_gate: 0.2, reverify_every: 2}",
                            "a.yaml");
  const RunConfig d = parseConfig(dumpConfig(c), "dump.yaml");
  EXPECT_FALSE(d.estimator.revisit.enabled);
  EXPECT_DOUBLE_EQ(d.estimator.revisit.min_path_gap, 80.0);
  EXPECT_DOUBLE_EQ(d.estimator.revisit.tracking_gate, 0.2);
  EXPECT_EQ(d.estimator.revisit.reverify_every, 2);
  EXPECT_EQ(d.estimator.kinematic.mode, FusionMode::kOff);
  EXPECT_DOUBLE_EQ(d.estimator.kinematic.elevation_prior_sigma, 0.2);
  EXPECT_DOUBLE_EQ(d.estimator.map.radius, 30.0);
  EXPECT_EQ(dumpConfig(d), dumpConfig(c));
}

TEST(ConfigLoader, CouplingSigmasTakeInfinityForAnUncoupledAxis) {
  // The default world-frame coupling holds z alone; `.inf` is YAML's infinity, and the dump writes it back so.
  const RunConfig defaults = parseConfig("", "a.yaml");
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(std::isinf(defaults.estimator.kinematic.world_coupling_sigmas[i])) << i;
  EXPECT_DOUBLE_EQ(defaults.estimator.kinematic.world_coupling_sigmas[5], 0.02);
  const RunConfig c = parseConfig("kinematic: {world_coupling_sigmas: [.inf, .inf, 0.3, .inf, .inf, 0.05]}", "a.yaml");
  EXPECT_DOUBLE_EQ(c.estimator.kinematic.world_coupling_sigmas[2], 0.3);
  EXPECT_TRUE(std::isinf(c.estimator.kinematic.world_coupling_sigmas[0]));
  EXPECT_NE(dumpConfig(c).find("world_coupling_sigmas: [.inf, .inf, 0.3, .inf, .inf, 0.05]"), std::string::npos);
  EXPECT_EQ(dumpConfig(parseConfig(dumpConfig(c), "dump.yaml")), dumpConfig(c));
  // Only the couplings have uncoupled axes: a step or a negative infinity is still an error naming the key.
  EXPECT_NE(errorOf("kinematic: {odometry_sigmas: [.inf, 1, 1, 1, 1, 1]}").find("kinematic.odometry_sigmas"),
            std::string::npos);
  EXPECT_NE(errorOf("kinematic: {world_coupling_sigmas: [-.inf, 1, 1, 1, 1, 1]}").find(".inf: that axis uncoupled"),
            std::string::npos);
}

TEST(ConfigLoader, ErrorsNameTheKey) {
  EXPECT_NE(errorOf("mapping: {radius: -1}").find("mapping.radius"), std::string::npos);
  EXPECT_NE(errorOf("mapping: {radiuss: 3}").find("mapping.radiuss"), std::string::npos);
  EXPECT_NE(errorOf("mapping: {radiuss: 3}").find("unknown key"), std::string::npos);
  EXPECT_NE(errorOf("kinematic: {mode: sideways}").find("kinematic.mode"), std::string::npos);
  EXPECT_NE(errorOf("lidar: {rings: many}").find("lidar.rings"), std::string::npos);
  EXPECT_NE(errorOf("kinematic: {coupling_sigmas: [1, 2]}").find("6 numbers"), std::string::npos);
  EXPECT_NE(errorOf("imu: {gravity: 1.0}").find("imu.gravity"), std::string::npos);
  EXPECT_NE(errorOf("bogus_section: {}").find("bogus_section"), std::string::npos);
  EXPECT_NE(errorOf("[1, 2").find("not valid YAML"), std::string::npos);
  EXPECT_NE(errorOf("lidar: {vertical_fov_deg: [10, -10]}").find("min < max"), std::string::npos);
  EXPECT_NE(errorOf("lidar_odometry: {max_degenerate_directions: 7}").find("lidar_odometry.max_degenerate_directions"),
            std::string::npos);
  EXPECT_NE(errorOf("lidar_odometry: {max_degenerate_directions: 1.5}").find("integer"), std::string::npos);
  EXPECT_NE(errorOf("revisit: {search_radius: 0}").find("revisit.search_radius"), std::string::npos);
  EXPECT_NE(errorOf("revisit: {sigmas: [1, 2]}").find("revisit.sigmas"), std::string::npos);
}

TEST(ConfigLoader, LidarPresetsLieUnderTheFilesOwnKeys) {
  const std::vector<std::string> names = lidarPresetNames();
  for (const char* n : {"mid360", "os1-128", "os1-64", "vlp16", "xt32"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  const RunConfig mid = parseConfig("lidar_preset: mid360\nlidar: {max_range: 30}", "m.yaml");
  EXPECT_EQ(mid.estimator.lidar.pattern, ScanPattern::kNonRepetitive);
  EXPECT_EQ(mid.estimator.features.method, FeatureMethod::kPoints);
  EXPECT_DOUBLE_EQ(mid.estimator.lidar.vertical_fov_max_deg, 52.0);  // from the preset
  EXPECT_DOUBLE_EQ(mid.estimator.lidar.max_range, 30.0);             // the file's own key wins
  const RunConfig os = parseConfig("lidar_preset: os1-128", "o.yaml");
  EXPECT_EQ(os.estimator.lidar.rings, 128);
  EXPECT_EQ(os.estimator.features.max_points, 20000);
  // Every preset is a valid config whose geometry differs from the defaults only where the sensor does.
  for (const std::string& n : names) EXPECT_NO_THROW(parseConfig("lidar_preset: " + n, n));
  const std::string bad = errorOf("lidar_preset: velodyne");
  EXPECT_NE(bad.find("lidar_preset"), std::string::npos) << bad;
  EXPECT_NE(bad.find("mid360"), std::string::npos) << bad;
  EXPECT_NE(errorOf("lidar: {scan_pattern: rosette}").find("lidar.scan_pattern"), std::string::npos);
  EXPECT_NE(errorOf("features: {extractor: deep}").find("features.extractor"), std::string::npos);
  EXPECT_NE(errorOf("features: {max_points: -5}").find("features.max_points"), std::string::npos);
  // The dump names the resolved values, so it reads back without the preset.
  EXPECT_EQ(dumpConfig(parseConfig(dumpConfig(mid), "d.yaml")), dumpConfig(mid));
}

TEST(ConfigLoader, MissingFileNamesIt) {
  try {
    loadConfig("/nonexistent/legslam.yaml");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/legslam.yaml"), std::string::npos);
  }
}

}  // namespace
}  // namespace legslam::io

namespace legslam::io {
namespace {

TEST(ConfigLoader, OverridesReplaceKeysAndAreValidated) {
  const RunConfig c = parseConfig("kinematic: {mode: off}\n", "o.yaml",
                                  {"kinematic.mode=parallel", "mapping.radius=25", "kinematic.coupling_sigmas=[1,1,1,5,5,0.1]"});
  EXPECT_EQ(c.estimator.kinematic.mode, FusionMode::kParallel);
  EXPECT_DOUBLE_EQ(c.estimator.map.radius, 25.0);
  EXPECT_DOUBLE_EQ(c.estimator.kinematic.world_coupling_sigmas[5], 0.1);
  EXPECT_THROW(parseConfig("", "o.yaml", {"mapping.radius"}), Error);
  try {
    parseConfig("", "o.yaml", {"mapping.radius=-3"});
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("mapping.radius"), std::string::npos);
  }
}

TEST(ConfigLoader, LidarClimbIsOnUnlessTurnedOffAndTheSlipChecksHaveTheirKeys) {
  // auto (the default): on for both odometry sources, now that the IMU slip check catches the slips.
  EXPECT_TRUE(parseConfig("", "a.yaml").estimator.kinematic.lidar_climb);
  EXPECT_TRUE(parseConfig("kinematic: {lidar_climb: auto}", "a.yaml").estimator.kinematic.lidar_climb);
  EXPECT_FALSE(parseConfig("kinematic: {lidar_climb: false}", "a.yaml").estimator.kinematic.lidar_climb);
  EXPECT_TRUE(parseConfig("kinematic: {source: joints}", "a.yaml").estimator.kinematic.lidar_climb);
  EXPECT_DOUBLE_EQ(parseConfig("", "a.yaml").estimator.kinematic.slips.imu_gate, 0.01);
  EXPECT_DOUBLE_EQ(parseConfig("kinematic: {slip_imu_gate: 0}", "a.yaml").estimator.kinematic.slips.imu_gate, 0.0);
  EXPECT_NE(errorOf("kinematic: {slip_imu_gate: -1}").find("kinematic.slip_imu_gate"), std::string::npos);
  EXPECT_DOUBLE_EQ(parseConfig("", "a.yaml").estimator.kinematic.slips.imu_confirm, 0.25);  // source: controller
  EXPECT_DOUBLE_EQ(parseConfig("kinematic: {source: joints}", "a.yaml").estimator.kinematic.slips.imu_confirm, 0.0);
  EXPECT_DOUBLE_EQ(parseConfig("kinematic: {slip_imu_confirm: 0}", "a.yaml").estimator.kinematic.slips.imu_confirm, 0.0);
  EXPECT_NE(errorOf("kinematic: {slip_imu_confirm: -0.5}").find("kinematic.slip_imu_confirm"), std::string::npos);
  EXPECT_TRUE(parseConfig("", "a.yaml", {"kinematic.lidar_climb=true"}).estimator.kinematic.lidar_climb);
  EXPECT_FALSE(
      parseConfig("kinematic: {source: joints, lidar_climb: false}", "a.yaml").estimator.kinematic.lidar_climb);
  const std::string e = errorOf("kinematic: {lidar_climb: maybe}");
  EXPECT_NE(e.find("kinematic.lidar_climb"), std::string::npos) << e;
  EXPECT_NE(e.find("auto"), std::string::npos) << e;
}

TEST(ConfigLoader, KeyframeRetirementKeys) {
  const RetirementConfig d = parseConfig("", "a.yaml").estimator.map.retirement;
  EXPECT_DOUBLE_EQ(d.settle_time, 60.0) << "on by default";
  const RetirementConfig c =
      parseConfig("mapping: {retire_after: 0, retire_pass_gap: 20, retire_pass_keyframes: 4}", "a.yaml")
          .estimator.map.retirement;
  EXPECT_DOUBLE_EQ(c.settle_time, 0.0);
  EXPECT_DOUBLE_EQ(c.pass_gap, 20.0);
  EXPECT_EQ(c.pass_keyframes, 4);
  EXPECT_NE(errorOf("mapping: {retire_after: -1}").find("mapping.retire_after"), std::string::npos);
  EXPECT_NE(errorOf("mapping: {retire_pass_keyframes: 0}").find("mapping.retire_pass_keyframes"),
            std::string::npos);
}

}  // namespace
}  // namespace legslam::io
