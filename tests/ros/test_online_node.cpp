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

#include <diagnostic_msgs/DiagnosticArray.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_srvs/Trigger.h>
#include <tf2_msgs/TFMessage.h>

#include <algorithm>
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
  size_t tf = 0, clouds = 0, cloud_points = 0, diagnostics = 0;
  size_t scan_messages = 0, scans_lost = 0;  ///< the node's newest /diagnostics
  std::string tf_child, cloud_frame, diagnostics_message;
  size_t path_poses = 0;
  Clock::time_point last = Clock::now();
};

/// One run of the node on the bag: what it published, and how it ended.
struct NodeRun {
  Received received;
  bool save_called = false, ended = false;
  int status = -1;
  std_srvs::Trigger::Response save_response;
  nlohmann::json snapshot;  ///< summary.json written by ~save while the run was going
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
    config_ = legslam::io::loadConfig(sim + "/config.yaml");
    bag_scans_ = readJson(dir_ / "offline" / "summary.json")["counts"]["scans"];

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
    subscribe();
    // The nodes run on the bag's clock (rosbag play --clock below), so that the latency from a scan's last
    // point is measured. This process stays on the wall clock: it was initialized before.
    ros::param::set("/use_sim_time", true);
    spinner_ = std::make_unique<ros::AsyncSpinner>(1);
    spinner_->start();

    // Run 1, an idle machine: twice real time, or a fifth of it in a sanitizer build, whose node is about five
    // times slower.
#ifdef LEGSLAM_SANITIZED_BUILD
    const std::string rate = "0.4", loaded_rate = "0.6";
#else
    const std::string rate = "2", loaded_rate = "3";
#endif
    // The node keeps every scan here (input.max_scan_lag 0: it never drops), so that it must give legslam
    // run's estimate on every scan even when the machine is busier than it should be.
    playThroughNode(idle_, "online", rate, {}, true, {"--set", "input.max_scan_lag=0"});
    // Run 2, a busy machine: two processes spinning at a higher priority than the node (nice 0 against its
    // 5) keep both cores busy, and the bag plays at three times real time. The node may drop scans; it must
    // count them, and its estimate must be `legslam run`'s on the scans it kept.
    {
      std::vector<std::unique_ptr<Process>> busy;
      for (int i = 0; i < 2; ++i) {
        busy.push_back(std::make_unique<Process>(std::vector<std::string>{"sh", "-c", "while :; do :; done"},
                                                 dir_ / ("busy" + std::to_string(i) + ".log")));
      }
      playThroughNode(loaded_, "online_loaded", loaded_rate, {"nice", "-n", "5"}, false);
    }
    // Run 3: a configured leg odometry topic nobody publishes (a controller that is not running). The order
    // waits for it for input.reorder_window once, then goes on without it. The node keeps every scan (that the
    // burst after the wait is not dropped for its age is io::dropScan's, tested on its own).
    playThroughNode(silent_, "online_silent", rate, {}, false,
                    {"--set", "topics.leg_odometry=/legs_not_running", "--set", "input.max_scan_lag=0"},
                    {config_.topics.lidar, config_.topics.imu});
    spinner_->stop();
    ASSERT_EQ(sh(bin + " run " + sim + "/data.bag --config " + sim + "/config.yaml --mode parallel --quiet " +
                 "--set topics.leg_odometry=/legs_not_running --out " + (dir_ / "offline_silent").string()),
              0);
    ASSERT_EQ(sh(bin + " run " + sim + "/data.bag --config " + sim + "/config.yaml --mode parallel --quiet " +
                 "--only-scans " + (dir_ / "online_loaded" / "trajectory_online.tum").string() + " --out " +
                 (dir_ / "offline_loaded").string()),
              0);
  }

  static void subscribe() {
    ros::NodeHandle nh;
    subscribers_.push_back(nh.subscribe<nav_msgs::Odometry>("/legslam/odometry", 10000, boost::function<void(const nav_msgs::Odometry::ConstPtr&)>([](const nav_msgs::Odometry::ConstPtr& m) {
      Received& r = *current_;
      std::lock_guard<std::mutex> lock(r.m);
      const auto& p = m->pose.pose;
      r.odometry.push_back(
          {m->header.stamp.toSec(), legslam::Pose3(Eigen::Quaterniond(p.orientation.w, p.orientation.x, p.orientation.y,
                                                                      p.orientation.z),
                                                   Eigen::Vector3d(p.position.x, p.position.y, p.position.z))});
      r.odometry_frame = m->header.frame_id;
      r.odometry_child = m->child_frame_id;
      r.last = Clock::now();
    })));
    subscribers_.push_back(nh.subscribe<tf2_msgs::TFMessage>("/tf", 10000, boost::function<void(const tf2_msgs::TFMessage::ConstPtr&)>([](const tf2_msgs::TFMessage::ConstPtr& m) {
      Received& r = *current_;
      std::lock_guard<std::mutex> lock(r.m);
      ++r.tf;
      if (!m->transforms.empty()) r.tf_child = m->transforms[0].child_frame_id;
    })));
    subscribers_.push_back(nh.subscribe<sensor_msgs::PointCloud2>("/legslam/cloud_registered", 100, boost::function<void(const sensor_msgs::PointCloud2::ConstPtr&)>([](const sensor_msgs::PointCloud2::ConstPtr& m) {
      Received& r = *current_;
      std::lock_guard<std::mutex> lock(r.m);
      ++r.clouds;
      r.cloud_points += m->width * m->height;
      r.cloud_frame = m->header.frame_id;
    })));
    subscribers_.push_back(nh.subscribe<nav_msgs::Path>("/legslam/path", 10, boost::function<void(const nav_msgs::Path::ConstPtr&)>([](const nav_msgs::Path::ConstPtr& m) {
      Received& r = *current_;
      std::lock_guard<std::mutex> lock(r.m);
      r.path_poses = m->poses.size();
    })));
    subscribers_.push_back(nh.subscribe<diagnostic_msgs::DiagnosticArray>("/diagnostics", 100, boost::function<void(const diagnostic_msgs::DiagnosticArray::ConstPtr&)>([](const diagnostic_msgs::DiagnosticArray::ConstPtr& m) {
      Received& r = *current_;
      std::lock_guard<std::mutex> lock(r.m);
      for (const auto& st : m->status) {
        if (st.name != "legslam: online SLAM") continue;
        ++r.diagnostics;
        r.diagnostics_message = st.message;
        for (const auto& kv : st.values) {
          if (kv.key == "scan_messages") r.scan_messages = std::stoul(kv.value);
          if (kv.key == "scans_lost") r.scans_lost = std::stoul(kv.value);
        }
      }
    })));
  }

  /// Starts the node (behind `prefix`, e.g. nice), plays the bag at `rate` into it, waits until it has caught
  /// up, optionally calls ~save, and interrupts it.
  /// `node_args` are added to the node's command line; `topics` are played (default: LiDAR, IMU, leg odometry).
  static void playThroughNode(NodeRun& run, const std::string& out, const std::string& rate,
                              const std::vector<std::string>& prefix, bool save,
                              const std::vector<std::string>& node_args = {},
                              std::vector<std::string> topics = {}) {
    current_ = &run.received;
    const std::string sim = (dir_ / "sim").string();
    std::vector<std::string> args = prefix;
    for (const std::string& a : {std::string(LEGSLAM_NODE_BINARY), std::string("--config"), sim + "/config.yaml",
                                 std::string("--mode"), std::string("parallel"), std::string("--out"),
                                 (dir_ / out).string()}) {
      args.push_back(a);
    }
    args.insert(args.end(), node_args.begin(), node_args.end());
    Process node(args, dir_ / (out + ".log"));
    ASSERT_TRUE(ros::service::waitForService("/legslam/save", ros::Duration(30.0)))
        << "legslam_node did not come up; see " << (dir_ / (out + ".log"));
    // Only the topics the node reads: --wait-for-subscribers waits for a subscriber on every played topic.
    const auto& t = config_.topics;
    if (topics.empty()) topics = {t.lidar, t.imu, t.leg_odometry};
    // A deep outgoing queue: rosbag play drops what a slow subscriber has not read once its queue (100 by
    // default) is full, and those losses are not what the test is about (the node counts them all the same).
    std::vector<std::string> play_args = {"rosbag", "play", "--quiet", "--wait-for-subscribers", "--delay", "1",
                                          "--queue", "10000",
                                          "--clock", "--hz", "200", "--rate", rate, sim + "/data.bag", "--topics"};
    play_args.insert(play_args.end(), topics.begin(), topics.end());
    Process play(play_args, dir_ / (out + "_play.log"));
    ASSERT_TRUE(play.wait(300.0)) << "rosbag play did not end";
    ASSERT_EQ(play.status(), 0) << "see " << (dir_ / (out + "_play.log"));
    // The node has caught up when every scan has reached it or been counted lost on the way (its /diagnostics
    // say) and nothing has been published for 2 s; a starved node may take minutes.
    const auto give_up = Clock::now() + std::chrono::minutes(10);
    while (Clock::now() < give_up) {
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      std::lock_guard<std::mutex> lock(run.received.m);
      const bool all_in = run.received.scan_messages + run.received.scans_lost >= bag_scans_;
      if (all_in && Clock::now() - run.received.last > std::chrono::seconds(2)) break;
    }
    if (save) {
      std_srvs::Trigger trigger;
      run.save_called = ros::service::call("/legslam/save", trigger);
      run.save_response = trigger.response;
      run.snapshot = fs::exists(dir_ / out / "summary.json") ? readJson(dir_ / out / "summary.json")
                                                            : nlohmann::json::object();
    }
    node.interrupt();
    run.ended = node.wait(120.0);
    run.status = node.status();
  }

  static void TearDownTestSuite() {
    subscribers_.clear();
    spinner_.reset();
    if (ros::isInitialized()) ros::shutdown();
    roscore_.reset();
    fs::remove_all(dir_);
  }

  static fs::path dir_;
  static size_t bag_scans_;
  static legslam::io::RunConfig config_;
  static std::unique_ptr<Process> roscore_;
  static std::unique_ptr<ros::AsyncSpinner> spinner_;
  static std::vector<ros::Subscriber> subscribers_;
  static Received* current_;
  static NodeRun idle_, loaded_, silent_;
};
fs::path OnlineNode::dir_;
size_t OnlineNode::bag_scans_ = 0;
legslam::io::RunConfig OnlineNode::config_;
std::unique_ptr<Process> OnlineNode::roscore_;
std::unique_ptr<ros::AsyncSpinner> OnlineNode::spinner_;
std::vector<ros::Subscriber> OnlineNode::subscribers_;
Received* OnlineNode::current_ = nullptr;
NodeRun OnlineNode::idle_, OnlineNode::loaded_, OnlineNode::silent_;

// The node's estimate must be the offline one to rounding: the same inputs in the same stamp order.
constexpr double kSameEstimate = 1e-6;  // m

TEST_F(OnlineNode, PublishesOdometryAndTfForEveryScan) {
  const nlohmann::json offline = readJson(dir_ / "offline" / "summary.json");
  const size_t scans = offline["counts"]["scans"];
  Received& r = idle_.received;
  std::lock_guard<std::mutex> lock(r.m);
  EXPECT_GT(scans, 250u);
  EXPECT_EQ(r.odometry.size(), scans);
  EXPECT_EQ(r.tf, scans);
  EXPECT_EQ(r.odometry_frame, "world");
  EXPECT_EQ(r.odometry_child, "base");
  EXPECT_EQ(r.tf_child, "base");
}

TEST_F(OnlineNode, PublishedOdometryMatchesOfflineRun) {
  // The node sees the bag's messages over TCP, one connection per topic, in whatever order they arrive; the
  // stamp order makes the estimate the offline one.
  const legslam::Trajectory offline = legslam::io::readTum((dir_ / "offline" / "trajectory_online.tum").string());
  Received& r = idle_.received;
  std::lock_guard<std::mutex> lock(r.m);
  size_t matched = 0;
  const double worst = maxPositionDifference(r.odometry, offline, &matched);
  EXPECT_EQ(matched, offline.size());
  EXPECT_LT(worst, kSameEstimate) << "largest position difference between published odometry and legslam run, m";
  std::printf("published odometry vs legslam run: %zu poses matched, largest difference %.2e m\n", matched, worst);
}

TEST_F(OnlineNode, SavedTrajectoryAtShutdownMatchesOfflineRun) {
  ASSERT_TRUE(idle_.ended) << "legslam_node did not end within 120 s of SIGINT";
  EXPECT_EQ(idle_.status, 0) << "see " << (dir_ / "online.log");
  const nlohmann::json s = readJson(dir_ / "online" / "summary.json");
  EXPECT_TRUE(s["completed"].get<bool>());
  EXPECT_EQ(s["mode"], "parallel");
  EXPECT_TRUE(s["diagnostics"]["kinematic_lane_active"].get<bool>());
  EXPECT_EQ(s["diagnostics"]["scans_lost"], 0);
  for (const auto& [topic, n] : s["diagnostics"]["inputs_lost"].items()) EXPECT_EQ(n, 0) << topic;
  EXPECT_EQ(s["diagnostics"]["online"]["scans_dropped"], 0);
  EXPECT_EQ(s["diagnostics"]["online"]["late_inputs"], 0);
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
  EXPECT_LT(worst, kSameEstimate);
  std::printf("saved trajectory vs legslam run: %zu poses matched, largest difference %.2e m\n", matched, worst);
  EXPECT_TRUE(fs::exists(dir_ / "online" / "map.pcd"));
  EXPECT_TRUE(fs::exists(dir_ / "online" / "keyframes.tum"));
  EXPECT_TRUE(fs::exists(dir_ / "online" / "kinematic_lane.tum"));
  // Its per-scan times and memory against data time, as legslam run reports them (the soak's figures).
  for (const char* key : {"scan_median_ms", "scan_p99_ms", "backend_median_ms", "backend_p99_ms"}) {
    ASSERT_TRUE(s["timing"].contains(key)) << key;
    EXPECT_GT(s["timing"][key].get<double>(), 0.0) << key;
  }
  EXPECT_EQ(s["timing"]["backend_by_graph_size"].size(), offline["timing"]["backend_by_graph_size"].size());
  EXPECT_GT(s["memory"]["peak_rss_mb"].get<double>(), 0.0);
  ASSERT_GE(s["memory"]["rss_by_time"].size(), 1u);
  EXPECT_EQ(s["memory"]["rss_by_time"].size(), offline["memory"]["rss_by_time"].size()) << "one per 600 scans";
}

TEST_F(OnlineNode, ReportsLatencyAndDiagnostics) {
  const nlohmann::json s = readJson(dir_ / "online" / "summary.json");
  const nlohmann::json& lat = s["diagnostics"]["online"]["latency_ms"];
  ASSERT_TRUE(lat.is_object()) << s["diagnostics"]["online"].dump();
  EXPECT_GT(lat["p50"].get<double>(), 0.0);
  EXPECT_GE(lat["p99"].get<double>(), lat["p50"].get<double>());
  // On the bag's clock (--clock, ticking every 5 ms): from the scan's last point, which adds the transport to
  // the node (in bag time: at 2x, a wall millisecond is two).
  const nlohmann::json& from_last = s["diagnostics"]["online"]["latency_from_last_point_ms"];
  ASSERT_TRUE(from_last.is_object()) << s["diagnostics"]["online"].dump();
  EXPECT_GE(from_last["p50"].get<double>(), lat["p50"].get<double>());
  std::printf("latency to the published pose, idle: from arrival p50 %.1f ms, p99 %.1f ms; from the last point "
              "p50 %.1f ms, p99 %.1f ms\n",
              lat["p50"].get<double>(), lat["p99"].get<double>(), from_last["p50"].get<double>(),
              from_last["p99"].get<double>());
  Received& r = idle_.received;
  std::lock_guard<std::mutex> lock(r.m);
  EXPECT_GT(r.diagnostics, 3u);  // once a second
  EXPECT_NE(r.diagnostics_message.find("scans processed"), std::string::npos) << r.diagnostics_message;
}

TEST_F(OnlineNode, SaveServiceWritesASnapshotOfTheRunningEstimate) {
  ASSERT_TRUE(idle_.save_called);
  EXPECT_TRUE(idle_.save_response.success) << idle_.save_response.message;
  EXPECT_NE(idle_.save_response.message.find("keyframes"), std::string::npos) << idle_.save_response.message;
  ASSERT_TRUE(idle_.snapshot.contains("completed"));
  EXPECT_FALSE(idle_.snapshot["completed"].get<bool>());  // a snapshot of a run still going
  EXPECT_GT(idle_.snapshot["counts"]["keyframes"].get<size_t>(), 10u);
}

TEST_F(OnlineNode, PublishesPathAndRegisteredCloudPerKeyframe) {
  const nlohmann::json offline = readJson(dir_ / "offline" / "summary.json");
  const size_t keyframes = offline["counts"]["keyframes"];
  Received& r = idle_.received;
  std::lock_guard<std::mutex> lock(r.m);
  EXPECT_EQ(r.path_poses, keyframes);
  EXPECT_GE(r.clouds + 2, keyframes);  // the first keyframes may come before the subscription connects
  EXPECT_GT(r.cloud_points, 100 * r.clouds);
  EXPECT_EQ(r.cloud_frame, "world");
}

TEST_F(OnlineNode, UnderLoadEveryScanIsProcessedOrCounted) {
  ASSERT_TRUE(loaded_.ended) << "legslam_node did not end within 120 s of SIGINT";
  EXPECT_EQ(loaded_.status, 0) << "see " << (dir_ / "online_loaded.log");
  const nlohmann::json s = readJson(dir_ / "online_loaded" / "summary.json");
  const nlohmann::json offline = readJson(dir_ / "offline" / "summary.json");
  const size_t processed = s["counts"]["scans"], arrived = s["counts"]["scan_messages"];
  const size_t dropped = s["diagnostics"]["online"]["scans_dropped"], lost = s["diagnostics"]["scans_lost"];
  EXPECT_EQ(arrived + lost, offline["counts"]["scans"].get<size_t>());
  EXPECT_EQ(processed + dropped, arrived);
  // How many it keeps depends on the machine (CI shares it, a sanitizer build is five times slower); the rule
  // is that every scan is accounted for. Dropping is cheap, so a starved node still processes the fresh ones.
  EXPECT_GE(processed, 30u);
  Received& r = loaded_.received;
  std::lock_guard<std::mutex> lock(r.m);
  EXPECT_EQ(r.odometry.size(), processed);
  std::printf("under load: %zu scans arrived, %zu processed, %zu dropped, %zu lost; latency p50 %.1f p99 %.1f ms\n",
              arrived, processed, dropped, lost, s["diagnostics"]["online"]["latency_ms"]["p50"].get<double>(),
              s["diagnostics"]["online"]["latency_ms"]["p99"].get<double>());
}

TEST_F(OnlineNode, UnderLoadTheEstimateIsTheOfflineOneOnTheScansKept) {
  // `legslam run --only-scans` of the node's processed scans: the same estimate, published and saved; unless
  // IMU or leg odometry messages were lost before reaching the node (a machine so busy that even its callbacks,
  // which run above the estimator, fell seconds behind): then they must be counted, and that is all.
  const nlohmann::json s = readJson(dir_ / "online_loaded" / "summary.json");
  size_t inputs_lost = 0;
  for (const auto& [topic, n] : s["diagnostics"]["inputs_lost"].items()) inputs_lost += n.get<size_t>();
  if (inputs_lost > 0) {
    EXPECT_TRUE(std::any_of(s["warnings"].begin(), s["warnings"].end(), [](const nlohmann::json& w) {
      return w.get<std::string>().find("lost before reaching the node") != std::string::npos;
    }));
    std::printf("under load: %zu IMU/leg messages lost before the node (counted): no offline equivalent\n",
                inputs_lost);
    return;
  }
  const legslam::Trajectory offline =
      legslam::io::readTum((dir_ / "offline_loaded" / "trajectory_online.tum").string());
  {
    Received& r = loaded_.received;
    std::lock_guard<std::mutex> lock(r.m);
    size_t matched = 0;
    const double worst = maxPositionDifference(r.odometry, offline, &matched);
    EXPECT_EQ(matched, offline.size());
    EXPECT_EQ(matched, r.odometry.size());
    EXPECT_LT(worst, kSameEstimate) << "published odometry under load vs legslam run --only-scans, m";
    std::printf("under load: published odometry vs legslam run --only-scans: %zu poses, largest difference %.2e m\n",
                matched, worst);
  }
  const legslam::Trajectory a = legslam::io::readTum((dir_ / "online_loaded" / "trajectory.tum").string());
  const legslam::Trajectory b = legslam::io::readTum((dir_ / "offline_loaded" / "trajectory.tum").string());
  size_t matched = 0;
  EXPECT_LT(maxPositionDifference(a, b, &matched), kSameEstimate);
  EXPECT_EQ(matched, b.size());
  // A dropped scan is a longer IMU and leg prediction, not a divergence: the estimate on the scans kept stays
  // near the one on every scan (within a tenth of the 50 m walk even when the machine leaves the node a quarter
  // of its scans; 0.03-0.15 m when it keeps half).
  const legslam::Trajectory all = legslam::io::readTum((dir_ / "offline" / "trajectory.tum").string());
  const double from_all = maxPositionDifference(a, all, &matched);
  EXPECT_EQ(matched, a.size());
  EXPECT_LT(from_all, 5.0) << "the estimate with dropped scans strays from the one with every scan, m";
  std::printf("under load: saved trajectory vs legslam run on every scan: largest difference %.3f m\n", from_all);
}

TEST_F(OnlineNode, ASilentConfiguredStreamCostsADelayOnceAndNoScans) {
  ASSERT_TRUE(silent_.ended);
  EXPECT_EQ(silent_.status, 0) << "see " << (dir_ / "online_silent.log");
  const nlohmann::json s = readJson(dir_ / "online_silent" / "summary.json");
  const nlohmann::json offline = readJson(dir_ / "offline" / "summary.json");
  EXPECT_EQ(s["counts"]["scans"], offline["counts"]["scans"]);
  EXPECT_EQ(s["diagnostics"]["online"]["scans_dropped"], 0);
  EXPECT_EQ(s["diagnostics"]["online"]["late_inputs"], 0);
  EXPECT_FALSE(s["diagnostics"]["kinematic_lane_active"].get<bool>());  // the baseline, as legslam run says
  // legslam run with the same missing topic gives the same estimate.
  const legslam::Trajectory offline_silent =
      legslam::io::readTum((dir_ / "offline_silent" / "trajectory_online.tum").string());
  Received& r = silent_.received;
  std::lock_guard<std::mutex> lock(r.m);
  size_t matched = 0;
  EXPECT_LT(maxPositionDifference(r.odometry, offline_silent, &matched), kSameEstimate);
  EXPECT_EQ(matched, offline_silent.size());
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
