// LIO-SAM params.yaml import: the mapped values, the extrinsics convention, the keys reported as unmapped,
// and that the result loads as a legslam config.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "legslam/core/error.hpp"
#include "legslam/io/config_loader.hpp"
#include "legslam/io/liosam_import.hpp"

namespace legslam {
namespace {

// A ROS1-layout LIO-SAM parameter file with the key names of LIO-SAM's config/params.yaml (values are
// LIO-SAM's defaults for a VLP-16 with its example IMU mounting).
const char* kParams = R"(lio_sam:
  pointCloudTopic: "points_raw"
  imuTopic: "imu_correct"
  odomTopic: "odometry/imu"
  gpsTopic: "odometry/gpsz"
  lidarFrame: "base_link"
  useGpsElevation: false
  gpsCovThreshold: 2.0
  savePCD: false
  sensor: velodyne
  N_SCAN: 16
  Horizon_SCAN: 1800
  lidarMinRange: 1.0
  lidarMaxRange: 1000.0
  imuAccNoise: 3.9939570888238808e-03
  imuGyrNoise: 1.5636343949698187e-03
  imuAccBiasN: 6.4356659353532566e-05
  imuGyrBiasN: 3.5640318696367613e-05
  imuGravity: 9.80511
  extrinsicTrans: [0.1, 0.0, -0.05]
  extrinsicRot: [-1, 0, 0,
                  0, 1, 0,
                  0, 0, -1]
  extrinsicRPY: [0, 1, 0, -1, 0, 0, 0, 0, 1]
  edgeFeatureMinValidNum: 10
  surfFeatureMinValidNum: 100
  mappingCornerLeafSize: 0.2
  mappingSurfLeafSize: 0.4
  surroundingkeyframeAddingDistThreshold: 1.0
  surroundingkeyframeAddingAngleThreshold: 0.2
  surroundingKeyframeSearchRadius: 50.0
  loopClosureEnableFlag: true
  loopClosureFrequency: 2.0
  historyKeyframeSearchRadius: 12.0
  historyKeyframeSearchTimeDiff: 40.0
  historyKeyframeFitnessScore: 0.3
)";

std::string writeTemp(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() / name;
  std::ofstream(p) << text;
  return p.string();
}

TEST(LioSamImport, MapsTopicsSensorImuExtrinsicsAndLoopClosure) {
  const std::string path = writeTemp("legslam_liosam_params.yaml", kParams);
  const io::LioSamImport imp = io::importLioSamParams(path);
  const EstimatorConfig& e = imp.config.estimator;
  EXPECT_EQ(imp.config.topics.lidar, "/points_raw");
  EXPECT_EQ(imp.config.topics.imu, "/imu_correct");
  EXPECT_EQ(e.lidar.rings, 16);
  EXPECT_EQ(e.lidar.columns, 1800);
  EXPECT_DOUBLE_EQ(e.lidar.max_range, 1000.0);
  EXPECT_DOUBLE_EQ(e.imu.noise.acc_noise, 3.9939570888238808e-03);
  EXPECT_DOUBLE_EQ(e.imu.noise.gyro_bias_walk, 3.5640318696367613e-05);
  EXPECT_DOUBLE_EQ(e.imu.noise.gravity.z(), -9.80511);
  // IMU vectors into the LiDAR (= base) frame: extrinsicRot; the IMU at extrinsicTrans.
  EXPECT_TRUE(e.extrinsics.base_lidar.t.isZero());
  const Eigen::Vector3d up_in_imu(0, 0, 1);
  EXPECT_LT((e.extrinsics.base_imu.q * up_in_imu - Eigen::Vector3d(0, 0, -1)).norm(), 1e-12);
  EXPECT_LT((e.extrinsics.base_imu.t - Eigen::Vector3d(0.1, 0.0, -0.05)).norm(), 1e-12);
  EXPECT_TRUE(e.loop.enabled);
  EXPECT_DOUBLE_EQ(e.loop.attempt_interval, 0.5);
  EXPECT_DOUBLE_EQ(e.loop.search_radius, 12.0);
  EXPECT_DOUBLE_EQ(e.loop.min_time_gap, 40.0);
  // Every key is accounted for: mapped or listed with a reason.
  size_t keys = 0;
  for (const char* c = kParams; *c; ++c) keys += (*c == ':' && c[1] == ' ');
  EXPECT_EQ(imp.mapped.size() + imp.unmapped.size(), keys);  // "key: value" lines ("lio_sam:" has no space)
  auto listed = [&](const std::string& k) {
    for (const auto& u : imp.unmapped)
      if (u.rfind(k + ":", 0) == 0) return true;
    return false;
  };
  for (const char* k : {"odomTopic", "gpsTopic", "savePCD", "sensor", "extrinsicRPY", "historyKeyframeFitnessScore"})
    EXPECT_TRUE(listed(k)) << k;
  // The printed config loads back with the same values.
  const io::RunConfig back = io::parseConfig(io::dumpConfig(imp.config), "imported");
  EXPECT_EQ(back.estimator.lidar.rings, 16);
  EXPECT_NEAR(back.estimator.imu.noise.acc_noise, e.imu.noise.acc_noise, 1e-12);  // printed to 10 digits
  EXPECT_LT((back.estimator.extrinsics.base_imu.q.coeffs() - e.extrinsics.base_imu.q.coeffs()).norm(), 1e-9);
  EXPECT_TRUE(back.estimator.loop.enabled);
  std::filesystem::remove(path);
}

TEST(LioSamImport, Ros2LayoutIsReadToo) {
  const std::string path =
      writeTemp("legslam_liosam_ros2.yaml", "/**:\n  ros__parameters:\n    N_SCAN: 32\n    Horizon_SCAN: 2048\n");
  const io::LioSamImport imp = io::importLioSamParams(path);
  EXPECT_EQ(imp.config.estimator.lidar.rings, 32);
  EXPECT_EQ(imp.config.estimator.lidar.columns, 2048);
  std::filesystem::remove(path);
}

/// The import of `text` fails with a message that names `key`.
void expectErrorNaming(const std::string& name, const std::string& text, const std::string& key) {
  const std::string path = writeTemp(name, text);
  try {
    io::importLioSamParams(path);
    ADD_FAILURE() << "expected an error naming " << key;
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what()).find(key), std::string::npos) << err.what();
  }
  std::filesystem::remove(path);
}

TEST(LioSamImport, BadValuesNameTheKey) {
  expectErrorNaming("legslam_liosam_bad1.yaml", "lio_sam:\n  extrinsicRot: [1, 0, 0, 0, 2, 0, 0, 0, 1]\n",
                    "extrinsicRot");
  expectErrorNaming("legslam_liosam_bad2.yaml", "lio_sam:\n  N_SCAN: sixteen\n", "N_SCAN");
}

}  // namespace
}  // namespace legslam
