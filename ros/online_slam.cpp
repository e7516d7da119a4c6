#include "online_slam.hpp"

#include <diagnostic_msgs/DiagnosticArray.h>
#include <nav_msgs/Path.h>
#include <tf2_msgs/TFMessage.h>

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "legslam/core/error.hpp"
#include "legslam/io/ros_messages.hpp"

namespace legslam::ros_node {

namespace {

// Queue lengths: long enough that nothing is dropped while a scan is being processed (a scan takes up to
// ~100 ms; IMU and leg odometry arrive at up to 1 kHz).
constexpr uint32_t kScanQueue = 50, kFastQueue = 5000;

ros::Time rosTime(double t) { return ros::Time(t); }

// Points (x y z intensity) moved by T into a PointCloud2 of four float32 fields.
sensor_msgs::PointCloud2 cloudMsg(const std::vector<Eigen::Vector4f>& points, const Pose3& T, double t,
                                  const std::string& frame) {
  sensor_msgs::PointCloud2 m;
  m.header.stamp = rosTime(t);
  m.header.frame_id = frame;
  m.height = 1;
  m.width = static_cast<uint32_t>(points.size());
  const char* names[] = {"x", "y", "z", "intensity"};
  for (uint32_t i = 0; i < 4; ++i) {
    sensor_msgs::PointField f;
    f.name = names[i];
    f.offset = 4 * i;
    f.datatype = sensor_msgs::PointField::FLOAT32;
    f.count = 1;
    m.fields.push_back(f);
  }
  m.point_step = 16;
  m.row_step = m.point_step * m.width;
  m.is_dense = true;
  m.data.resize(m.row_step);
  const Eigen::Matrix3f R = T.q.toRotationMatrix().cast<float>();
  const Eigen::Vector3f tr = T.t.cast<float>();
  float* out = reinterpret_cast<float*>(m.data.data());
  for (const Eigen::Vector4f& p : points) {
    const Eigen::Vector3f w = R * p.head<3>() + tr;
    *out++ = w.x();
    *out++ = w.y();
    *out++ = w.z();
    *out++ = p.w();
  }
  return m;
}

}  // namespace

OnlineSlam::OnlineSlam(ros::NodeHandle& nh, ros::NodeHandle& private_nh, NodeOptions options)
    : options_(std::move(options)),
      estimator_(options_.config.estimator),
      inputs_(io::runInputsFor(options_.config)),
      feed_(estimator_, options_.config, inputs_) {
  std::error_code ec;
  std::filesystem::create_directories(options_.out_dir, ec);
  if (!std::filesystem::is_directory(options_.out_dir)) {
    throw Error(options_.out_dir + ": cannot create output directory");
  }
  const io::BagTopics& t = inputs_.topics;
  if (t.lidar.empty() || t.imu.empty()) throw Error(options_.config.source + ": topics.lidar and topics.imu are required");
  const auto hints = ros::TransportHints().tcpNoDelay();
  subscribers_.push_back(nh.subscribe(t.lidar, kScanQueue, &OnlineSlam::onScan, this, hints));
  subscribers_.push_back(nh.subscribe(t.imu, kFastQueue, &OnlineSlam::onImu, this, hints));
  if (!t.leg_odometry.empty()) {
    subscribers_.push_back(nh.subscribe(t.leg_odometry, kFastQueue, &OnlineSlam::onLegOdometry, this, hints));
  }
  if (inputs_.fk) {
    subscribers_.push_back(nh.subscribe(t.joint_states, kFastQueue, &OnlineSlam::onJointState, this, hints));
    if (!t.foot_contacts.empty()) {
      subscribers_.push_back(nh.subscribe(t.foot_contacts, kFastQueue, &OnlineSlam::onFootContacts, this, hints));
    }
  }
  if (!t.gnss.empty()) subscribers_.push_back(nh.subscribe(t.gnss, kScanQueue, &OnlineSlam::onGnss, this, hints));
  odometry_pub_ = private_nh.advertise<nav_msgs::Odometry>("odometry", 100);
  path_pub_ = private_nh.advertise<nav_msgs::Path>("path", 2, true);
  cloud_pub_ = private_nh.advertise<sensor_msgs::PointCloud2>("cloud_registered", 5);
  tf_pub_ = nh.advertise<tf2_msgs::TFMessage>("/tf", 100);
  diagnostics_pub_ = nh.advertise<diagnostic_msgs::DiagnosticArray>("/diagnostics", 10);
  save_service_ = private_nh.advertiseService("save", &OnlineSlam::onSave, this);
  worker_ = std::thread([this] { work(); });
  diagnostics_timer_ = nh.createWallTimer(ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) {
    std::unique_lock<std::mutex> lock(estimator_mutex_, std::try_to_lock);
    if (lock.owns_lock() && wallNow() - last_diagnostics_ >= 1.0) publishDiagnostics();
  });
  if (!options_.quiet) {
    const std::string legs =
        inputs_.fk ? "FK from " + t.joint_states : (t.leg_odometry.empty() ? "(none)" : t.leg_odometry);
    ROS_INFO("legslam: mode %s; lidar %s, imu %s, leg odometry %s; outputs to %s",
             toString(options_.config.estimator.kinematic.mode), t.lidar.c_str(), t.imu.c_str(), legs.c_str(),
             options_.out_dir.c_str());
  }
}

OnlineSlam::~OnlineSlam() {
  {
    std::lock_guard<std::mutex> lock(input_mutex_);
    feed_.finish();
    stop_ = true;
  }
  input_ready_.notify_one();
  if (worker_.joinable()) worker_.join();
}

template <typename Push>
void OnlineSlam::queueInput(Push&& push) {
  {
    std::lock_guard<std::mutex> lock(input_mutex_);
    push();
  }
  input_ready_.notify_one();
}

double OnlineSlam::stamp(const ros::Time& header, const std::string& topic) {
  bool zero = false;
  const double t = io::stampOr(header, ros::Time::now().toSec(), &zero);
  if (zero) ++zero_stamps_[topic];
  return t;
}

void OnlineSlam::dropped(const std::string& topic) { ++dropped_messages_[topic]; }

bool OnlineSlam::SeqGaps::add(uint32_t seq) {
  const bool first = last && seq > *last + 1 && lost == 0;
  if (last && seq > *last + 1) lost += seq - *last - 1;
  last = seq;
  return first;
}

void OnlineSlam::checkSeq(const std::string& topic, uint32_t seq) {
  if (input_seq_[topic].add(seq)) {
    ROS_WARN("legslam: messages lost on %s before reaching the node (its callbacks fell behind the data)",
             topic.c_str());
  }
}

void OnlineSlam::fail(const std::string& what) {
  if (!error_.empty()) return;
  error_ = what;
  ROS_FATAL("legslam: %s; shutting down (outputs are written)", what.c_str());
  ros::requestShutdown();
}

void OnlineSlam::onScan(const sensor_msgs::PointCloud2::ConstPtr& msg) {
  if (finished_) return;
  const double arrived = wallNow();
  const std::string& topic = inputs_.topics.lidar;
  // A gap in the publisher's sequence numbers: scans were dropped before reaching the node, usually because it
  // fell behind the data and the subscriber queue overflowed. Counted and said once.
  if (scan_seq_.add(msg->header.seq)) {
    ROS_WARN("legslam: scans lost on %s (the node is slower than the data?)", topic.c_str());
  }
  scans_lost_ = scan_seq_.lost;
  Scan scan;
  try {
    size_t dropped_points = 0;
    scan = io::scanFromMsg(*msg, stamp(msg->header.stamp, topic), "topic '" + topic + "'", &dropped_points);
    dropped_points_ += dropped_points;
  } catch (const Error& e) {
    // A cloud legslam cannot decode: said once, and the scan is skipped (the node keeps running).
    if (dropped_messages_[topic]++ == 0) ROS_ERROR("legslam: %s", e.what());
    return;
  }
  ++scan_messages_;
  // From the last point to now by the ROS clock: meaningful on a live robot (or `rosbag play --clock` with
  // use_sim_time), not when a bag is played against the wall clock. A played clock ticks at --hz (100 Hz by
  // default), so it may show the scan a tick before its last point: up to 50 ms early counts as 0.
  const double transport = ros::Time::now().toSec() - io::sweepEnd(scan);
  const bool same_clock = transport > -0.05 && transport < 10.0;
  const Arrival a{arrived, same_clock ? std::max(0.0, transport) : std::nan("")};
  queueInput([&] {
    arrivals_[scan.stamp] = a;
    feed_.pushScan(std::move(scan));
  });
}

void OnlineSlam::onImu(const sensor_msgs::Imu::ConstPtr& msg) {
  if (finished_) return;
  checkSeq(inputs_.topics.imu, msg->header.seq);
  const std::optional<ImuSample> s = io::imuFromMsg(*msg, stamp(msg->header.stamp, inputs_.topics.imu));
  if (!s) return dropped(inputs_.topics.imu);
  ++imu_;
  queueInput([&] { feed_.pushImu(*s); });
}

void OnlineSlam::onLegOdometry(const nav_msgs::Odometry::ConstPtr& msg) {
  if (finished_) return;
  const std::string& topic = inputs_.topics.leg_odometry;
  checkSeq(topic, msg->header.seq);
  const std::optional<LegOdometry> o = io::legOdometryFromMsg(*msg, stamp(msg->header.stamp, topic));
  if (!o) return dropped(topic);
  ++leg_odometry_;
  queueInput([&] { feed_.pushLegOdometry(*o); });
}

std::optional<JointState> OnlineSlam::jointsFrom(const sensor_msgs::JointState& msg, const std::string& topic) {
  checkSeq(topic, msg.header.seq);
  std::optional<JointState> j = io::jointStateFromMsg(msg, stamp(msg.header.stamp, topic), nullptr);
  if (!j) dropped(topic);
  return j;
}

void OnlineSlam::onJointState(const sensor_msgs::JointState::ConstPtr& msg) {
  if (finished_) return;
  const std::optional<JointState> j = jointsFrom(*msg, inputs_.topics.joint_states);
  if (!j) return;
  ++joint_states_;
  queueInput([&] { feed_.pushJointState(*j); });
}

void OnlineSlam::onFootContacts(const sensor_msgs::JointState::ConstPtr& msg) {
  if (finished_) return;
  const std::optional<JointState> j = jointsFrom(*msg, inputs_.topics.foot_contacts);
  if (!j) return;
  queueInput([&] { feed_.pushFootContacts(*j); });
}

void OnlineSlam::onGnss(const sensor_msgs::NavSatFix::ConstPtr& msg) {
  if (finished_) return;
  const GnssFix f = io::gnssFromMsg(*msg, stamp(msg->header.stamp, inputs_.topics.gnss));
  ++gnss_;
  const std::optional<GnssPosition> p = enu_.convert(f, options_.config.estimator.gnss.default_sigma);
  if (!p) {
    ++gnss_no_fix_;
    return;
  }
  queueInput([&] { feed_.pushGnss(*p); });
}

void OnlineSlam::work() {
  // Below the callbacks: taking messages in never waits for the estimator, so a busy node drops whole scans by
  // its own rule instead of losing IMU samples in a full subscriber queue (Linux threads have their own nice).
  const int nice = getpriority(PRIO_PROCESS, 0);
  setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), std::min(19, nice + 5));
  const double max_lag = options_.config.input.max_scan_lag;
  while (true) {
    std::optional<io::FeedItem> item;
    bool drop = false;
    {
      std::unique_lock<std::mutex> lock(input_mutex_);
      input_ready_.wait(lock, [&] {
        item = feed_.next();
        if (!item) idle_newest_ = feed_.ordering().newestArrival();  // caught up with all that can go
        return item.has_value() || stop_;
      });
      if (!item) return;  // stopped, and everything delivered
      // Too far behind the data: the scan is dropped whole (the IMU and the legs carry the pose across it).
      // Behind means busy all along, too: scans the ordering held for a silent stream come out old in one
      // burst, and a worker that was idle just before catches up with them.
      if (item->kind == io::FeedItem::Kind::kScan && max_lag > 0.0) {
        const Scan& scan = std::get<Scan>(item->data);
        drop = io::dropScan(io::sweepEnd(scan), feed_.ordering().newestArrival(), idle_newest_, max_lag);
        if (drop) arrivals_.erase(scan.stamp);
      }
    }
    std::lock_guard<std::mutex> lock(estimator_mutex_);
    if (drop) {
      if (scans_dropped_++ == 0) {
        ROS_WARN("legslam: the node is more than input.max_scan_lag = %.2f s behind the data: dropping scans "
                 "(counted in summary.json and /diagnostics)", max_lag);
      }
      continue;
    }
    if (!error_.empty()) continue;  // an input error ended the run: the rest is not processed
    const std::optional<double> scan_stamp =
        item->kind == io::FeedItem::Kind::kScan ? std::optional<double>(std::get<Scan>(item->data).stamp) : std::nullopt;
    try {
      publish(feed_.deliver(std::move(*item)));
    } catch (const Error& e) {
      fail(e.what());
    }
    if (scan_stamp) {
      if (!first_scan_stamp_) first_scan_stamp_ = scan_stamp;
      memory_.onScan(*scan_stamp - *first_scan_stamp_, estimator_.diagnostics());
    }
    if (wallNow() - last_diagnostics_ >= 1.0) publishDiagnostics();
  }
}

void OnlineSlam::publish(const std::vector<ScanResult>& results) {
  bool new_keyframe = false;
  for (const ScanResult& r : results) {
    nav_msgs::Odometry odom;
    odom.header.stamp = rosTime(r.t);
    odom.header.frame_id = options_.world_frame;
    odom.child_frame_id = options_.base_frame;
    odom.pose.pose = io::poseToMsg(r.T_world_base);
    // Body-frame twist from the previous published pose (the estimator's velocity state is per keyframe).
    if (last_published_ && r.t > last_published_->t) {
      const double dt = r.t - last_published_->t;
      const Pose3 d = last_published_->T_world_base.inverse() * r.T_world_base;
      const Eigen::AngleAxisd aa(d.q);
      const Eigen::Vector3d v = d.t / dt, w = aa.axis() * aa.angle() / dt;
      odom.twist.twist.linear.x = v.x();
      odom.twist.twist.linear.y = v.y();
      odom.twist.twist.linear.z = v.z();
      odom.twist.twist.angular.x = w.x();
      odom.twist.twist.angular.y = w.y();
      odom.twist.twist.angular.z = w.z();
    }
    odometry_pub_.publish(odom);
    tf2_msgs::TFMessage tf;
    geometry_msgs::TransformStamped ts;
    ts.header = odom.header;
    ts.child_frame_id = options_.base_frame;
    ts.transform.translation.x = r.T_world_base.t.x();
    ts.transform.translation.y = r.T_world_base.t.y();
    ts.transform.translation.z = r.T_world_base.t.z();
    ts.transform.rotation = odom.pose.pose.orientation;
    tf.transforms.push_back(ts);
    tf_pub_.publish(tf);
    last_published_ = r;
    std::optional<Arrival> arrival;
    {
      std::lock_guard<std::mutex> lock(input_mutex_);
      const auto it = arrivals_.find(r.t);
      if (it != arrivals_.end()) arrival = it->second;
      arrivals_.erase(arrivals_.begin(), arrivals_.upper_bound(r.t));  // this scan's and any skipped before it
    }
    if (arrival) {
      const double ms = 1e3 * (wallNow() - arrival->wall);
      latency_ms_.push_back(ms);
      if (std::isfinite(arrival->transport)) latency_last_point_ms_.push_back(ms + 1e3 * arrival->transport);
    }
    new_keyframe = new_keyframe || r.keyframe;
  }
  if (!new_keyframe) return;
  // The path is the keyframes as smoothed so far; the registered cloud is the newest keyframe's.
  const Trajectory keyframes = estimator_.keyframePoses();
  if (path_pub_.getNumSubscribers() > 0) {
    nav_msgs::Path path;
    path.header.stamp = rosTime(keyframes.back().t);
    path.header.frame_id = options_.world_frame;
    for (const StampedPose& p : keyframes) {
      geometry_msgs::PoseStamped ps;
      ps.header.stamp = rosTime(p.t);
      ps.header.frame_id = options_.world_frame;
      ps.pose = io::poseToMsg(p.pose);
      path.poses.push_back(ps);
    }
    path_pub_.publish(path);
  }
  if (cloud_pub_.getNumSubscribers() > 0) {
    const size_t k = keyframes.size() - 1;
    cloud_pub_.publish(cloudMsg(estimator_.keyframeCloud(k), estimator_.keyframeLidarPose(k), keyframes.back().t,
                                options_.world_frame));
  }
}

}  // namespace legslam::ros_node
