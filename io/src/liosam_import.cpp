#include "legslam/io/liosam_import.hpp"

#include <yaml-cpp/yaml.h>

#include <Eigen/Geometry>
#include <functional>
#include <map>

#include "legslam/core/error.hpp"

namespace legslam::io {

namespace {

/// The map holding LIO-SAM's parameters: under `lio_sam` (ROS1), `/**` -> `ros__parameters` (ROS2), or the
/// document itself.
YAML::Node parameterMap(const YAML::Node& root) {
  if (root["lio_sam"] && root["lio_sam"].IsMap()) return root["lio_sam"];
  if (root["/**"] && root["/**"]["ros__parameters"]) return root["/**"]["ros__parameters"];
  return root;
}

std::string topicName(std::string t) { return (!t.empty() && t[0] != '/') ? "/" + t : t; }

}  // namespace

LioSamImport importLioSamParams(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw Error(path + ": cannot read LIO-SAM parameters: " + e.what());
  }
  const YAML::Node p = parameterMap(root);
  if (!p.IsMap()) throw Error(path + ": expected a mapping of LIO-SAM parameters");
  LioSamImport out;
  RunConfig& c = out.config;
  EstimatorConfig& e = c.estimator;

  auto as = [&](const std::string& key, auto& value) {
    try {
      value = p[key].as<std::remove_reference_t<decltype(value)>>();
    } catch (const YAML::Exception&) {
      throw Error(path + ": LIO-SAM key '" + key + "': unexpected value type");
    }
  };
  // key -> what to do with its value; returns the legslam key it went to.
  using Setter = std::function<std::string(const std::string&)>;
  auto value = [&](auto& target, const char* to) -> Setter {  // a number or flag taken as it is
    return [&, to](const std::string& k) {
      as(k, target);
      return std::string(to);
    };
  };
  auto topic = [&](std::string& target, const char* to) -> Setter {
    return [&, to](const std::string& k) {
      std::string t;
      as(k, t);
      target = topicName(t);
      return std::string(to);
    };
  };
  std::map<std::string, Setter> setters = {
      {"pointCloudTopic", topic(c.topics.lidar, "topics.lidar")},
      {"imuTopic", topic(c.topics.imu, "topics.imu")},
      {"N_SCAN", value(e.lidar.rings, "lidar.rings")},
      {"Horizon_SCAN", value(e.lidar.columns, "lidar.columns")},
      {"lidarMinRange", value(e.lidar.min_range, "lidar.min_range")},
      {"lidarMaxRange", value(e.lidar.max_range, "lidar.max_range")},
      // LIO-SAM's IMU noises are GTSAM's continuous-time sigmas, as legslam's densities are.
      {"imuAccNoise", value(e.imu.noise.acc_noise, "imu.acc_noise")},
      {"imuGyrNoise", value(e.imu.noise.gyro_noise, "imu.gyro_noise")},
      {"imuAccBiasN", value(e.imu.noise.acc_bias_walk, "imu.acc_bias_walk")},
      {"imuGyrBiasN", value(e.imu.noise.gyro_bias_walk, "imu.gyro_bias_walk")},
      {"imuGravity", [&](const std::string& k) { double g; as(k, g); e.imu.noise.gravity = Eigen::Vector3d(0, 0, -g); return std::string("imu.gravity"); }},
      {"edgeThreshold", value(e.features.edge_threshold, "features.edge_threshold")},
      {"surfThreshold", value(e.features.surf_threshold, "features.surf_threshold")},
      {"edgeFeatureMinValidNum", value(e.matcher.min_edges, "matcher.min_edges")},
      {"surfFeatureMinValidNum", value(e.matcher.min_planes, "matcher.min_planes")},
      {"odometrySurfLeafSize", value(e.features.surf_leaf, "features.surf_leaf")},
      {"mappingCornerLeafSize", value(e.map.edge_leaf, "mapping.edge_leaf")},
      {"mappingSurfLeafSize", value(e.map.surf_leaf, "mapping.surf_leaf")},
      {"surroundingkeyframeAddingDistThreshold", value(e.keyframes.distance, "keyframes.distance")},
      {"surroundingkeyframeAddingAngleThreshold", value(e.keyframes.angle, "keyframes.angle")},
      {"surroundingKeyframeDensity", value(e.map.keyframe_density, "mapping.keyframe_density")},
      {"surroundingKeyframeSearchRadius", value(e.map.radius, "mapping.radius")},
      {"loopClosureEnableFlag", value(e.loop.enabled, "loop_closure.enabled")},
      {"loopClosureFrequency", [&](const std::string& k) {
         double f;
         as(k, f);
         if (!(f > 0)) throw Error(path + ": LIO-SAM key '" + k + "': expected a positive frequency");
         e.loop.attempt_interval = 1.0 / f;
         return std::string("loop_closure.attempt_interval (1 / frequency)");
       }},
      {"historyKeyframeSearchRadius", value(e.loop.search_radius, "loop_closure.search_radius")},
      {"historyKeyframeSearchTimeDiff", value(e.loop.min_time_gap, "loop_closure.min_time_gap")},
      {"historyKeyframeSearchNum", value(e.loop.submap_keyframes, "loop_closure.submap_keyframes")},
      {"useGpsElevation", value(e.gnss.use_elevation, "gnss.use_elevation")},
      {"gpsCovThreshold", value(e.gnss.max_covariance, "gnss.max_covariance")},
  };
  const std::map<std::string, std::string> reasons = {
      {"odomTopic", "legslam publishes no IMU-rate odometry topic offline"},
      {"gpsTopic", "LIO-SAM reads navsat_transform's nav_msgs/Odometry; set topics.gnss to the receiver's sensor_msgs/NavSatFix"},
      {"lidarFrame", "frames: legslam's base is the frame of extrinsics (here the LiDAR, as LIO-SAM's)"},
      {"baselinkFrame", "frames are not used offline"},
      {"odometryFrame", "frames are not used offline"},
      {"mapFrame", "frames are not used offline"},
      {"useImuHeadingInitialization", "legslam starts at yaw 0; the GNSS frame is aligned by yaw instead"},
      {"poseCovThreshold", "legslam computes no marginal pose covariance to gate GNSS with"},
      {"savePCD", "legslam run always writes map.pcd (--no-map to skip, --keyframe-clouds for per-keyframe clouds)"},
      {"savePCDDirectory", "outputs go to `legslam run --out DIR` (nothing there is deleted)"},
      {"sensor", "point fields are detected from the PointCloud2 (legslam info shows which are used)"},
      {"downsampleRate", "no ring downsampling; use a coarser features.surf_leaf"},
      {"imuRPYWeight", "roll and pitch come from the factor graph (gravity through the IMU factors)"},
      {"extrinsicRPY", "only used for 9-axis IMU orientation; legslam reads orientation in the IMU frame given by extrinsicRot (imu.use_orientation)"},
      {"z_tollerance", "no planar-motion constraint"},
      {"rotation_tollerance", "no planar-motion constraint"},
      {"numberOfCores", "see matcher.threads and smoother.threads"},
      {"mappingProcessInterval", "every scan is matched offline"},
      {"surroundingKeyframeSize", "the submap is set by mapping.radius and mapping.recent_time"},
      {"historyKeyframeFitnessScore", "different fitness measure: see loop_closure.max_rmse (m)"},
      {"globalMapVisualizationSearchRadius", "visualization only"},
      {"globalMapVisualizationPoseDensity", "visualization only"},
      {"globalMapVisualizationLeafSize", "visualization only; map.pcd's voxel is --map-leaf"},
  };

  // Extrinsics: LIO-SAM rotates IMU vectors into the LiDAR frame with extrinsicRot and places the IMU at
  // extrinsicTrans in it (its imuPreintegration: lidar2Imu = (I, extrinsicTrans)). legslam's base is then
  // the LiDAR frame: T_base_lidar = identity, T_base_imu = (extrinsicRot, extrinsicTrans).
  if (p["extrinsicRot"] || p["extrinsicTrans"]) {
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    Eigen::Vector3d t = Eigen::Vector3d::Zero();
    if (p["extrinsicRot"]) {
      std::vector<double> v;
      as("extrinsicRot", v);
      if (v.size() != 9) throw Error(path + ": LIO-SAM key 'extrinsicRot': expected 9 numbers (row-major 3x3)");
      R = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(v.data());
      if ((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-3 || R.determinant() < 0) {
        throw Error(path + ": LIO-SAM key 'extrinsicRot': not a rotation matrix (orthonormal, determinant +1)");
      }
      out.mapped.push_back("extrinsicRot -> extrinsics.imu.rpy");
    }
    if (p["extrinsicTrans"]) {
      std::vector<double> v;
      as("extrinsicTrans", v);
      if (v.size() != 3) throw Error(path + ": LIO-SAM key 'extrinsicTrans': expected 3 numbers");
      t = Eigen::Vector3d(v[0], v[1], v[2]);
      out.mapped.push_back("extrinsicTrans -> extrinsics.imu.translation");
    }
    e.extrinsics.base_lidar = Pose3::identity();
    e.extrinsics.base_imu = Pose3(Eigen::Quaterniond(R).normalized(), t);
  }
  for (const auto& kv : p) {
    const std::string key = kv.first.as<std::string>();
    if (key == "extrinsicRot" || key == "extrinsicTrans") continue;
    if (auto it = setters.find(key); it != setters.end()) {
      out.mapped.push_back(key + " -> " + it->second(key));
    } else if (auto r = reasons.find(key); r != reasons.end()) {
      out.unmapped.push_back(key + ": " + r->second);
    } else {
      out.unmapped.push_back(key + ": not a LIO-SAM parameter legslam knows");
    }
  }
  // legslam's own topics that LIO-SAM has no counterpart for stay at their defaults; the run is the
  // baseline until topics.leg_odometry is set.
  c.source = path;
  return out;
}

}  // namespace legslam::io
