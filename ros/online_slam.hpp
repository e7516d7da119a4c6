#pragma once
// legslam online: the Estimator behind ROS1 subscribers and publishers. Messages go through the same
// conversions and checks as a bag's (io/ros_messages.hpp); every processed scan is published as odometry and
// TF, every keyframe as the path and the registered cloud; outputs are written on request (~save) and by
// shutdown(), in the layout of `legslam run`.
#include <ros/ros.h>

#include <nav_msgs/Odometry.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/NavSatFix.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_srvs/Trigger.h>

#include <map>
#include <optional>
#include <string>

#include "legslam/core/estimator/estimator.hpp"
#include "legslam/io/config_loader.hpp"
#include "legslam/io/estimator_feed.hpp"
#include "legslam/io/gnss.hpp"
#include "legslam/io/run_setup.hpp"

namespace legslam::ros_node {

struct NodeOptions {
  io::RunConfig config;
  std::string out_dir;
  std::string world_frame = "world", base_frame = "base";
  double map_leaf = 0.0;  ///< voxel of map.pcd, m; 0: the config's map.map_leaf
  bool write_map = true;
  bool quiet = false;
};

class OnlineSlam {
 public:
  /// Subscribes to the config's topics (global names), advertises ~odometry, ~path, ~cloud_registered, /tf
  /// and the ~save service on `private_nh`.
  OnlineSlam(ros::NodeHandle& nh, ros::NodeHandle& private_nh, NodeOptions options);

  /// Processes what is queued, runs the final optimization and writes the outputs and summary.json.
  void shutdown();

  const EstimatorDiagnostics& diagnostics() const { return estimator_.diagnostics(); }
  /// The input error that ended the run (empty: none).
  const std::string& error() const { return error_; }

 private:
  void onScan(const sensor_msgs::PointCloud2::ConstPtr& msg);
  void onImu(const sensor_msgs::Imu::ConstPtr& msg);
  void onLegOdometry(const nav_msgs::Odometry::ConstPtr& msg);
  void onJointState(const sensor_msgs::JointState::ConstPtr& msg);
  void onFootContacts(const sensor_msgs::JointState::ConstPtr& msg);
  void onGnss(const sensor_msgs::NavSatFix::ConstPtr& msg);
  bool onSave(std_srvs::Trigger::Request& request, std_srvs::Trigger::Response& response);

  void publish(const std::vector<ScanResult>& results);
  /// Writes the outputs of the estimate so far (final: after finish()); returns a one-line account.
  std::string writeOutputs(bool final);
  double stamp(const ros::Time& header, const std::string& topic);
  void dropped(const std::string& topic);
  /// The message as a JointState (joints or foot contacts), or nullopt counted as dropped on `topic`.
  std::optional<JointState> jointsFrom(const sensor_msgs::JointState& msg, const std::string& topic);
  /// An input error the run cannot go on from (an accelerometer in g): logged, and the node shuts down.
  void fail(const std::string& what);

  NodeOptions options_;
  Estimator estimator_;
  io::RunInputs inputs_;
  io::EstimatorFeed feed_;  ///< the checks and FK between messages and the estimator, as for a bag
  io::EnuConverter enu_;    ///< GNSS: the first valid fix is the ENU origin
  std::vector<ros::Subscriber> subscribers_;
  ros::Publisher odometry_pub_, path_pub_, cloud_pub_, tf_pub_;
  ros::ServiceServer save_service_;
  std::optional<ScanResult> last_published_;
  std::optional<uint32_t> last_scan_seq_;  ///< header.seq of the last scan: gaps are scans dropped on the way
  size_t scans_lost_ = 0;                  ///< (the subscriber queue overflows when the node is slower than the data)
  size_t scans_ = 0, imu_ = 0, leg_odometry_ = 0, joint_states_ = 0, gnss_ = 0, gnss_no_fix_ = 0, dropped_points_ = 0;
  std::map<std::string, size_t> dropped_messages_, zero_stamps_;  ///< per topic
  std::string error_;  ///< the input error that ended the run, if any
  bool finished_ = false;
};

}  // namespace legslam::ros_node
