// The online node for real: a roscore on a loopback port, `legslam_node`, and `rosbag play` of a simulated
// bag (fixed seed). What the node publishes and saves must match `legslam run` on the same bag.
#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <ros/ros.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_srvs/Trigger.h>
#include <tf2_msgs/TFMessage.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <nlohmann/json.hpp>
#include <thread>

#include "legslam/io/config_loader.hpp"
#include "legslam/io/trajectory_io.hpp"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

int sh(const std::string& cmd) { return std::system(cmd.c_str()); }

nlohmann::json readJson(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

/// A child process whose output goes to a log file; interrupted (SIGINT) and reaped when destroyed.
class Process {
 public:
  Process(const std::vector<std::string>& args, const fs::path& log) {
    pid_ = ::fork();
    if (pid_ == 0) {
      ::setpgid(0, 0);  // its own group: roscore's children are interrupted with it
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      std::vector<char*> argv;
      for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      ::execvp(argv[0], argv.data());
      ::_exit(127);
    }
  }
  ~Process() {
    if (running()) {
      interrupt();
      if (!wait(20.0)) {
        ::kill(-pid_, SIGKILL);
        wait(5.0);
      }
    }
  }
  void interrupt() { ::kill(-pid_, SIGINT); }
  bool running() { return pid_ > 0 && !status_; }
  /// Waits up to `seconds`; true when the process ended (its exit status in status()).
  bool wait(double seconds) {
    const auto end = Clock::now() + std::chrono::duration<double>(seconds);
    while (running()) {
      int st = 0;
      if (::waitpid(pid_, &st, WNOHANG) == pid_) {
        status_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
        break;
      }
      if (Clock::now() > end) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return true;
  }
  int status() const { return status_.value_or(-1); }

 private:
  pid_t pid_ = -1;
  std::optional<int> status_;
};

int freeLoopbackPort() {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof(a));
  socklen_t len = sizeof(a);
  ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(s);
  return ntohs(a.sin_port);
}

double maxPositionDifference(const legslam::Trajectory& a, const legslam::Trajectory& b, size_t* matched) {
  double worst = 0.0;
  *matched = 0;
  size_t j = 0;
  for (const legslam::StampedPose& p : a) {
    while (j < b.size() && b[j].t < p.t - 1e-6) ++j;
    if (j == b.size() || std::abs(b[j].t - p.t) > 1e-6) continue;
    worst = std::max(worst, (p.pose.t - b[j].pose.t).norm());
    ++*matched;
  }
  return worst;
}

struct Received {
  std::mutex m;
  legslam::Trajectory odometry;
  std::string odometry_frame, odometry_child;
  size_t tf = 0, clouds = 0, cloud_points = 0;
  std::string tf_child, cloud_frame;
  size_t path_poses = 0;
  Clock::time_point last = Clock::now();
};

class OnlineNode : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("legslam_ros_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    const std::string sim = (dir_ / "sim").string(), bin = LEGSLAM_BINARY;
    ASSERT_EQ(sh(bin + " sim --world factory --seed 5 --length-m 50 --quiet --out " + sim), 0);
    ASSERT_EQ(sh(bin + " run " + sim + "/data.bag --config " + sim + "/config.yaml --mode parallel --quiet --out " +
                 (dir_ / "offline").string()),
              0);
    const legslam::io::RunConfig config = legslam::io::loadConfig(sim + "/config.yaml");

    // A private ROS world: master on a free loopback port, logs under the test directory.
    const std::string uri = "http://127.0.0.1:" + std::to_string(freeLoopbackPort());
    ::setenv("ROS_MASTER_URI", uri.c_str(), 1);
    ::setenv("ROS_IP", "127.0.0.1", 1);
    ::setenv("ROS_HOME", (dir_ / "ros_home").c_str(), 1);
    ::setenv("ROS_LOG_DIR", (dir_ / "ros_log").c_str(), 1);
    const std::string port = uri.substr(uri.rfind(':') + 1);
    roscore_ = std::make_unique<Process>(std::vector<std::string>{"roscore", "-p", port}, dir_ / "roscore.log");
    int argc = 0;
    ros::init(argc, nullptr, "legslam_test", ros::init_options::NoSigintHandler | ros::init_options::AnonymousName);
    const auto deadline = Clock::now() + std::chrono::seconds(30);
    while (!ros::master::check() && Clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(200));
    ASSERT_TRUE(ros::master::check()) << "roscore did not start; see " << (dir_ / "roscore.log");

    node_ = std::make_unique<Process>(
        std::vector<std::string>{LEGSLAM_NODE_BINARY, "--config", sim + "/config.yaml", "--mode", "parallel", "--out",
                                 (dir_ / "online").string()},
        dir_ / "node.log");
    ASSERT_TRUE(ros::service::waitForService("/legslam/save", ros::Duration(30.0)))
        << "legslam_node did not come up; see " << (dir_ / "node.log");

    ros::NodeHandle nh;
    subscribers_.push_back(nh.subscribe<nav_msgs::Odometry>("/legslam/odometry", 10000, boost::function<void(const nav_msgs::Odometry::ConstPtr&)>([](const nav_msgs::Odometry::ConstPtr& m) {
      std::lock_guard<std::mutex> lock(received_.m);
      const auto& p = m->pose.pose;
      received_.odometry.push_back(
          {m->header.stamp.toSec(), legslam::Pose3(Eigen::Quaterniond(p.orientation.w, p.orientation.x, p.orientation.y,
                                                                      p.orientation.z),
                                                   Eigen::Vector3d(p.position.x, p.position.y, p.position.z))});
      received_.odometry_frame = m->header.frame_id;
      received_.odometry_child = m->child_frame_id;
      received_.last = Clock::now();
    })));
    subscribers_.push_back(nh.subscribe<tf2_msgs::TFMessage>("/tf", 10000, boost::function<void(const tf2_msgs::TFMessage::ConstPtr&)>([](const tf2_msgs::TFMessage::ConstPtr& m) {
      std::lock_guard<std::mutex> lock(received_.m);
      ++received_.tf;
      if (!m->transforms.empty()) received_.tf_child = m->transforms[0].child_frame_id;
    })));
    subscribers_.push_back(nh.subscribe<sensor_msgs::PointCloud2>("/legslam/cloud_registered", 100, boost::function<void(const sensor_msgs::PointCloud2::ConstPtr&)>([](const sensor_msgs::PointCloud2::ConstPtr& m) {
      std::lock_guard<std::mutex> lock(received_.m);
      ++received_.clouds;
      received_.cloud_points += m->width * m->height;
      received_.cloud_frame = m->header.frame_id;
    })));
    subscribers_.push_back(nh.subscribe<nav_msgs::Path>("/legslam/path", 10, boost::function<void(const nav_msgs::Path::ConstPtr&)>([](const nav_msgs::Path::ConstPtr& m) {
      std::lock_guard<std::mutex> lock(received_.m);
      received_.path_poses = m->poses.size();
    })));
    spinner_ = std::make_unique<ros::AsyncSpinner>(1);
    spinner_->start();

    // Only the topics the node reads: --wait-for-subscribers waits for a subscriber on every played topic.
    // Twice real time, or a fifth of it in a sanitizer build, whose node is about five times slower and
    // would otherwise lose scans (which the test rightly counts as a failure).
#ifdef LEGSLAM_SANITIZED_BUILD
    const std::string rate = "0.4";
#else
    const std::string rate = "2";
#endif
    const auto& t = config.topics;
    Process play({"rosbag", "play", "--quiet", "--wait-for-subscribers", "--delay", "1", "--rate", rate,
                  sim + "/data.bag", "--topics", t.lidar, t.imu, t.leg_odometry},
                 dir_ / "play.log");
    ASSERT_TRUE(play.wait(240.0)) << "rosbag play did not end";
    ASSERT_EQ(play.status(), 0) << "see " << (dir_ / "play.log");
    // The node has caught up when nothing has been published for 2 s.
    while (true) {
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      std::lock_guard<std::mutex> lock(received_.m);
      if (Clock::now() - received_.last > std::chrono::seconds(2)) break;
    }
    std_srvs::Trigger save;
    save_called_ = ros::service::call("/legslam/save", save);
    save_response_ = save.response;
    snapshot_ = fs::exists(dir_ / "online" / "summary.json") ? readJson(dir_ / "online" / "summary.json")
                                                               : nlohmann::json::object();
    node_->interrupt();
    node_ended_ = node_->wait(120.0);
    spinner_->stop();
  }

  static void TearDownTestSuite() {
    subscribers_.clear();
    spinner_.reset();
    if (ros::isInitialized()) ros::shutdown();
    node_.reset();
    roscore_.reset();
    fs::remove_all(dir_);
  }

  static fs::path dir_;
  static std::unique_ptr<Process> roscore_, node_;
  static std::unique_ptr<ros::AsyncSpinner> spinner_;
  static std::vector<ros::Subscriber> subscribers_;
  static Received received_;
  static bool save_called_, node_ended_;
  static std_srvs::Trigger::Response save_response_;
  static nlohmann::json snapshot_;
};
fs::path OnlineNode::dir_;
std::unique_ptr<Process> OnlineNode::roscore_, OnlineNode::node_;
std::unique_ptr<ros::AsyncSpinner> OnlineNode::spinner_;
std::vector<ros::Subscriber> OnlineNode::subscribers_;
Received OnlineNode::received_;
bool OnlineNode::save_called_ = false, OnlineNode::node_ended_ = false;
std_srvs::Trigger::Response OnlineNode::save_response_;
nlohmann::json OnlineNode::snapshot_;

TEST_F(OnlineNode, PublishesOdometryAndTfForEveryScan) {
  const nlohmann::json offline = readJson(dir_ / "offline" / "summary.json");
  const size_t scans = offline["counts"]["scans"];
  std::lock_guard<std::mutex> lock(received_.m);
  EXPECT_GT(scans, 250u);
  EXPECT_EQ(received_.odometry.size(), scans);
  EXPECT_EQ(received_.tf, scans);
  EXPECT_EQ(received_.odometry_frame, "world");
  EXPECT_EQ(received_.odometry_child, "base");
  EXPECT_EQ(received_.tf_child, "base");
}

TEST_F(OnlineNode, PublishedOdometryMatchesOfflineRun) {
  // The node sees the bag's messages over TCP in nearly the bag's order; the estimate must be the offline one.
  const legslam::Trajectory offline = legslam::io::readTum((dir_ / "offline" / "trajectory_online.tum").string());
  std::lock_guard<std::mutex> lock(received_.m);
  size_t matched = 0;
  const double worst = maxPositionDifference(received_.odometry, offline, &matched);
  EXPECT_EQ(matched, offline.size());
  EXPECT_LT(worst, 0.05) << "largest position difference between published odometry and legslam run, m";
  std::printf("published odometry vs legslam run: %zu poses matched, largest difference %.2e m\n", matched, worst);
}

TEST_F(OnlineNode, SavedTrajectoryAtShutdownMatchesOfflineRun) {
  ASSERT_TRUE(node_ended_) << "legslam_node did not end within 120 s of SIGINT";
  EXPECT_EQ(node_->status(), 0) << "see " << (dir_ / "node.log");
  const nlohmann::json s = readJson(dir_ / "online" / "summary.json");
  EXPECT_TRUE(s["completed"].get<bool>());
  EXPECT_EQ(s["mode"], "parallel");
  EXPECT_TRUE(s["diagnostics"]["kinematic_lane_active"].get<bool>());
  EXPECT_EQ(s["diagnostics"]["scans_lost"], 0);
  const nlohmann::json offline = readJson(dir_ / "offline" / "summary.json");
  EXPECT_EQ(s["counts"]["keyframes"], offline["counts"]["keyframes"]);
  // The estimator's own diagnostics and the loop-closure counters are written by the same code as legslam
  // run's: the same keys, and on the same data the same match failures and divergence episodes.
  for (const char* key : {"degenerate_scans", "failed_matches", "rejected_matches", "divergence_episodes"}) {
    ASSERT_TRUE(s["diagnostics"].contains(key)) << key;
    EXPECT_EQ(s["diagnostics"][key], offline["diagnostics"][key]) << key;
  }
  EXPECT_EQ(s["loop_closure"]["enabled"], offline["loop_closure"]["enabled"]);
  const legslam::Trajectory a = legslam::io::readTum((dir_ / "online" / "trajectory.tum").string());
  const legslam::Trajectory b = legslam::io::readTum((dir_ / "offline" / "trajectory.tum").string());
  size_t matched = 0;
  const double worst = maxPositionDifference(a, b, &matched);
  EXPECT_EQ(matched, b.size());
  EXPECT_LT(worst, 0.05);
  std::printf("saved trajectory vs legslam run: %zu poses matched, largest difference %.2e m\n", matched, worst);
  EXPECT_TRUE(fs::exists(dir_ / "online" / "map.pcd"));
  EXPECT_TRUE(fs::exists(dir_ / "online" / "keyframes.tum"));
  EXPECT_TRUE(fs::exists(dir_ / "online" / "kinematic_lane.tum"));
}

TEST_F(OnlineNode, SaveServiceWritesASnapshotOfTheRunningEstimate) {
  ASSERT_TRUE(save_called_);
  EXPECT_TRUE(save_response_.success) << save_response_.message;
  EXPECT_NE(save_response_.message.find("keyframes"), std::string::npos) << save_response_.message;
  ASSERT_TRUE(snapshot_.contains("completed"));
  EXPECT_FALSE(snapshot_["completed"].get<bool>());  // a snapshot of a run still going
  EXPECT_GT(snapshot_["counts"]["keyframes"].get<size_t>(), 10u);
}

TEST_F(OnlineNode, PublishesPathAndRegisteredCloudPerKeyframe) {
  const nlohmann::json offline = readJson(dir_ / "offline" / "summary.json");
  const size_t keyframes = offline["counts"]["keyframes"];
  std::lock_guard<std::mutex> lock(received_.m);
  EXPECT_EQ(received_.path_poses, keyframes);
  EXPECT_GE(received_.clouds + 2, keyframes);  // the first keyframes may come before the subscription connects
  EXPECT_GT(received_.cloud_points, 100 * received_.clouds);
  EXPECT_EQ(received_.cloud_frame, "world");
}

}  // namespace

namespace {
TEST(OnlineNodeInput, BadConfigIsOneLineNamingTheKeyAndExitOne) {
  // Checked before the node talks to any master: no roscore needed.
  const fs::path dir = fs::temp_directory_path() / ("legslam_ros_bad_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "bad.yaml") << "imu:\n  max_gap: -1\n";
  const std::string cmd = std::string(LEGSLAM_NODE_BINARY) + " --config " + (dir / "bad.yaml").string() +
                          " --out " + (dir / "out").string() + " 2> " + (dir / "err").string();
  const int status = std::system(cmd.c_str());
  EXPECT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  std::ifstream in(dir / "err");
  std::string line, rest;
  std::getline(in, line);
  EXPECT_NE(line.find("imu.max_gap"), std::string::npos) << line;
  EXPECT_NE(line.find("bad.yaml"), std::string::npos) << line;
  EXPECT_FALSE(std::getline(in, rest)) << "more than one line: " << rest;
  fs::remove_all(dir);
}
}  // namespace
