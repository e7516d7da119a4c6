#pragma once
// legslam online: the Estimator behind ROS1 subscribers and publishers. Messages go through the same
// conversions, checks and stamp ordering as a bag's (io/ros_messages.hpp, io/estimator_feed.hpp), so the node
// gives `legslam run`'s estimate whatever the CPU load and the arrival order. The ROS callbacks only convert
// and queue; one worker thread runs the estimator and publishes every processed scan as odometry and TF,
// every keyframe as the path and the registered cloud, and /diagnostics once a second. When the worker has
// been busy for more than input.max_scan_lag seconds of data and a scan is that far behind the newest input, it
// drops the scan whole (counted, like scans lost before reaching the node); `legslam run --only-scans trajectory_online.tum` reproduces the estimate on the scans
// kept. Outputs are written on request (~save) and by shutdown(), in the layout of `legslam run`.
#include <ros/ros.h>

#include <nav_msgs/Odometry.h>
#include <nlohmann/json.hpp>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/NavSatFix.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_srvs/Trigger.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "legslam/core/estimator/estimator.hpp"
#include "legslam/io/config_loader.hpp"
#include "legslam/io/estimator_feed.hpp"
#include "legslam/io/gnss.hpp"
#include "legslam/io/process_memory.hpp"
#include "legslam/io/run_setup.hpp"

namespace legslam::ros_node {

/// Seconds on the steady clock (arrival and latency times, the diagnostics' period).
inline double wallNow() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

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
  /// Subscribes to the config's topics (global names), advertises ~odometry, ~path, ~cloud_registered, /tf,
  /// /diagnostics and the ~save service on `private_nh`, and starts the worker.
  OnlineSlam(ros::NodeHandle& nh, ros::NodeHandle& private_nh, NodeOptions options);
  ~OnlineSlam();

  /// Processes what is queued, runs the final optimization and writes the outputs and summary.json. Call from
  /// the thread that spins the callbacks, after they stopped.
  void shutdown();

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

  /// The worker: delivers the inputs in stamp order, drops scans it is too far behind for, publishes.
  void work();
  void publish(const std::vector<ScanResult>& results);
  void publishDiagnostics();
  /// summary.json's diagnostics.online: drops, the ordering's backlog and late inputs, latency quantiles.
  /// Needs input_mutex_ (the ordering) and the worker's figures (estimator_mutex_ or the worker itself).
  nlohmann::json onlineJson() const;
  /// Writes the outputs of the estimate so far (final: after finish()); returns a one-line account.
  std::string writeOutputs(bool final);
  double stamp(const ros::Time& header, const std::string& topic);
  void dropped(const std::string& topic);
  /// Counts a gap in `topic`'s header.seq (messages lost before the node), warning once per topic.
  void checkSeq(const std::string& topic, uint32_t seq);
  /// The message as a JointState (joints or foot contacts), or nullopt counted as dropped on `topic`.
  std::optional<JointState> jointsFrom(const sensor_msgs::JointState& msg, const std::string& topic);
  /// An input error the run cannot go on from (an accelerometer in g): logged, and the node shuts down.
  void fail(const std::string& what);
  /// Runs `push` (a push into feed_) under input_mutex_ and wakes the worker.
  template <typename Push>
  void queueInput(Push&& push);

  NodeOptions options_;
  Estimator estimator_;
  io::RunInputs inputs_;
  io::EstimatorFeed feed_;  ///< the checks, the stamp order and the FK between messages and the estimator
  io::EnuConverter enu_;    ///< GNSS: the first valid fix is the ENU origin
  std::vector<ros::Subscriber> subscribers_;
  ros::Publisher odometry_pub_, path_pub_, cloud_pub_, tf_pub_, diagnostics_pub_;
  ros::ServiceServer save_service_;
  ros::WallTimer diagnostics_timer_;  ///< /diagnostics while the worker is idle (it publishes itself when busy)

  // Between the callbacks (push side of feed_, arrivals_) and the worker (feed_.next()).
  std::mutex input_mutex_;
  std::condition_variable input_ready_;
  bool stop_ = false;  ///< the worker ends once the ordering is empty
  /// The newest input stamp when the worker last found nothing to do: how long it has been busy, in data time.
  double idle_newest_ = 0;
  struct Arrival {
    double wall;       ///< steady clock, s, when the scan reached the node
    double transport;  ///< s from its last point to then, by the ROS clock; NaN when that clock is not the stamps'
  };
  std::map<double, Arrival> arrivals_;  ///< scans waiting to be published, by stamp

  // The worker's: the estimator, the publishing and its figures; save and shutdown take the same lock.
  std::mutex estimator_mutex_;
  std::thread worker_;
  std::vector<double> latency_ms_, latency_last_point_ms_;  ///< per published scan
  io::MemoryTimeline memory_;              ///< resident memory against data time (summary.json's memory)
  std::optional<double> first_scan_stamp_;  ///< of the first scan processed
  size_t scans_dropped_ = 0;  ///< by input.max_scan_lag
  double last_diagnostics_ = 0;
  std::optional<ScanResult> last_published_;
  /// Messages lost before reaching the node, seen as gaps in a topic's header.seq (a subscriber queue overflows
  /// when the node's callbacks fall behind the data).
  struct SeqGaps {
    std::optional<uint32_t> last;
    size_t lost = 0;
    /// Counts the gap before `seq`; true the first time one is seen.
    bool add(uint32_t seq);
  };
  SeqGaps scan_seq_;
  std::atomic<size_t> scans_lost_{0};      ///< scan_seq_.lost, for the worker's /diagnostics
  std::map<std::string, SeqGaps> input_seq_;  ///< IMU, leg odometry, joint states, contacts: per topic
  std::atomic<size_t> scan_messages_{0};   ///< scans that reached the node, for /diagnostics
  size_t imu_ = 0, leg_odometry_ = 0, joint_states_ = 0, gnss_ = 0, gnss_no_fix_ = 0, dropped_points_ = 0;
  std::map<std::string, size_t> dropped_messages_, zero_stamps_;  ///< per topic
  std::string error_;  ///< the input error that ended the run, if any (set under estimator_mutex_)
  bool finished_ = false;
};

}  // namespace legslam::ros_node
