// Reading real ROS1 bags (evo's example bags) and round trips through bags written with rosbag::Bag.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>

#include "io/cloud_builder.hpp"
#include "legslam/core/error.hpp"
#include "legslam/io/bag_reader.hpp"
#include "legslam/io/testing/bag_fixtures.hpp"

namespace fs = std::filesystem;
using namespace legslam;
using namespace legslam::io;

namespace {

const std::string kData = LEGSLAM_DATA_DIR;
const std::string kRosExample = kData + "/rosbag/ROS_example.bag";
const std::string kTfExample = kData + "/rosbag/tf_example.bag";

const TopicSummary* findTopic(const BagSummary& s, const std::string& name) {
  for (const auto& t : s.topics)
    if (t.name == name) return &t;
  return nullptr;
}

}  // namespace

TEST(BagReaderRealData, RosExampleSummaryListsThreePoseTopics) {
  const BagSummary s = summarizeBag(kRosExample);
  EXPECT_FALSE(s.compressed);
  EXPECT_EQ(s.compression, "none");
  ASSERT_EQ(s.topics.size(), 3u);
  for (const char* name : {"groundtruth", "ORB-SLAM", "S-PTAM"}) {
    const TopicSummary* t = findTopic(s, name);
    ASSERT_NE(t, nullptr) << name;
    EXPECT_EQ(t->type, "geometry_msgs/PoseStamped");
    EXPECT_GT(t->count, 100u);
    EXPECT_GE(t->first_time, s.start_time);
    EXPECT_LE(t->last_time, s.end_time);
  }
  EXPECT_EQ(findTopic(s, "groundtruth")->count, 12765u);
  // The data README gives the bag's length: 889 s.
  EXPECT_NEAR(s.duration, 889.0, 1.0);
  size_t total = 0;
  for (const auto& t : s.topics) total += t.count;
  EXPECT_EQ(total, s.messages);
}

TEST(BagReaderRealData, ReadPoseTopicReturnsAllGroundTruthPosesInOrder) {
  const Trajectory gt = readPoseTopic(kRosExample, "groundtruth");
  ASSERT_EQ(gt.size(), 12765u);
  for (size_t i = 1; i < gt.size(); ++i) ASSERT_GT(gt[i].t, gt[i - 1].t) << "at " << i;
  const BagSummary s = summarizeBag(kRosExample);
  // Header stamps lie within a few seconds of the bag's receive times.
  EXPECT_NEAR(gt.front().t, findTopic(s, "groundtruth")->first_time, 5.0);
  EXPECT_NEAR(gt.back().t, findTopic(s, "groundtruth")->last_time, 5.0);
  // The ground truth moves (not all identity), and every rotation is a unit quaternion.
  double path = 0;
  for (size_t i = 1; i < gt.size(); ++i) path += (gt[i].pose.t - gt[i - 1].pose.t).norm();
  EXPECT_GT(path, 10.0);
  for (const auto& p : gt) ASSERT_NEAR(p.pose.q.norm(), 1.0, 1e-9);
  // A leading '/' in the configured name is optional.
  EXPECT_EQ(readPoseTopic(kRosExample, "/groundtruth").size(), gt.size());
}

TEST(BagReaderRealData, ReadBagDeliversGroundTruthLikeReadPoseTopic) {
  BagTopics topics;
  topics.ground_truth = "groundtruth";
  Trajectory got;
  std::vector<double> progress;
  MeasurementSink sink;
  sink.on_ground_truth = [&](const StampedPose& p) { got.push_back(p); };
  sink.on_progress = [&](double f) {
    progress.push_back(f);
    return true;
  };
  const BagReadStats stats = readBag(kRosExample, topics, sink);
  EXPECT_EQ(stats.ground_truth, 12765u);
  EXPECT_EQ(got.size(), 12765u);
  EXPECT_EQ(stats.dropped_messages, 0u);
  EXPECT_FALSE(stats.stopped_early);
  ASSERT_FALSE(progress.empty());
  EXPECT_TRUE(std::is_sorted(progress.begin(), progress.end()));
  EXPECT_DOUBLE_EQ(progress.back(), 1.0);
  const Trajectory ref = readPoseTopic(kRosExample, "groundtruth");
  EXPECT_DOUBLE_EQ(stats.first_time, ref.front().t);
  EXPECT_DOUBLE_EQ(stats.last_time, ref.back().t);
}

TEST(BagReaderRealData, ProgressCallbackStopsEarly) {
  BagTopics topics;
  topics.ground_truth = "groundtruth";
  size_t delivered = 0;
  MeasurementSink sink;
  sink.on_ground_truth = [&](const StampedPose&) { ++delivered; };
  sink.on_progress = [](double f) { return f < 0.5; };
  const BagReadStats stats = readBag(kRosExample, topics, sink);
  EXPECT_TRUE(stats.stopped_early);
  EXPECT_GT(delivered, 1000u);
  EXPECT_LT(delivered, 12765u);
}

TEST(BagReaderRealData, Lz4TfBagSummarizes) {
  const BagSummary s = summarizeBag(kTfExample);
  EXPECT_TRUE(s.compressed);
  EXPECT_NE(s.compression.find("lz4"), std::string::npos);
  const TopicSummary* tf = findTopic(s, "/tf");
  const TopicSummary* tf_static = findTopic(s, "/tf_static");
  ASSERT_NE(tf, nullptr);
  ASSERT_NE(tf_static, nullptr);
  EXPECT_EQ(tf->type, "tf2_msgs/TFMessage");
  EXPECT_EQ(tf_static->type, "tf2_msgs/TFMessage");
  EXPECT_GT(tf->count, 0u);
  EXPECT_GT(tf_static->count, 0u);
  size_t total = 0;
  for (const auto& t : s.topics) total += t.count;
  EXPECT_EQ(total, s.messages);
}

// ---------------------------------------------------------------------------------------------------------
// Round trips: bags written with rosbag::Bag (through the test-support writer), read back with readBag.

namespace {

struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() / ("legslam_bag_test_" + std::to_string(::getpid()) + "_" +
                                        std::to_string(reinterpret_cast<uintptr_t>(this)));
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
};

// One delivered or expected measurement: kind and header time (plus the bag time it was written with).
struct Event {
  std::string kind;
  double t;
  double bag_time;
};

// What the fixture bag contains, in the values the reader must return.
struct FixtureContent {
  std::vector<std::pair<double, fixtures::RawCloud>> clouds;  // bag time, cloud
  std::vector<std::vector<float>> cloud_point_times;          // per-point relative times (s), as written
  std::vector<std::pair<double, ImuSample>> imu;
  std::vector<std::pair<double, LegOdometry>> odom;
  std::vector<std::pair<double, JointState>> joints, contacts;
  std::vector<std::pair<double, StampedPose>> gt;
};

FixtureContent makeContent() {
  FixtureContent c;
  const double t0 = 1000.0;
  // Three Velodyne sweeps at 10 Hz; each message arrives at the end of its sweep.
  for (int k = 0; k < 3; ++k) {
    test::CloudBuilder b(test::velodyneFields(), test::kVelodynePointStep);
    std::vector<float> times;
    for (int i = 0; i < 6; ++i) {
      const float rel = -0.05f + 0.018f * static_cast<float>(i);  // Velodyne: may be negative
      b.add({{"x", 1.0 + i + 10 * k},
             {"y", -2.0 * i},
             {"z", 0.25 * i},
             {"intensity", 7.0 * i},
             {"ring", static_cast<double>(i % 4)},
             {"time", rel}});
      times.push_back(rel);
    }
    fixtures::RawCloud cloud;
    cloud.stamp = t0 + 0.1 * k;
    cloud.fields = b.fields();
    cloud.data = b.data();
    cloud.width = b.width();
    cloud.point_step = b.pointStep();
    cloud.row_step = b.rowStep();
    c.clouds.push_back({cloud.stamp + 0.1 + 0.0003, cloud});
    c.cloud_point_times.push_back(times);
  }
  for (int i = 0; i < 60; ++i) {  // 200 Hz IMU, orientation on every other sample
    ImuSample s;
    s.t = t0 - 0.02 + 0.005 * i;
    s.acc = {0.1 * i, -0.2, 9.81 + 0.01 * i};
    s.gyro = {0.001 * i, 0.002, -0.003 * i};
    if (i % 2 == 0) s.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.01 * i, Eigen::Vector3d::UnitZ()));
    c.imu.push_back({s.t + 0.0011, s});
  }
  for (int i = 0; i < 12; ++i) {  // 50 Hz leg odometry, covariance on some
    LegOdometry o;
    o.t = t0 + 0.02 * i + 0.0005;
    o.pose = Pose3(Eigen::Quaterniond(Eigen::AngleAxisd(0.05 * i, Eigen::Vector3d(0.2, 0.3, 1).normalized())),
                   Eigen::Vector3d(0.01 * i, 0.002 * i, 0.3));
    o.linear_velocity = {0.5, 0.01 * i, -0.02};
    o.angular_velocity = {0.0, 0.1, 0.01 * i};
    if (i % 3 == 0) {
      Eigen::Matrix<double, 6, 6> cov = Eigen::Matrix<double, 6, 6>::Identity() * (0.01 + i);
      cov(0, 1) = cov(1, 0) = 0.003;
      o.covariance = cov;
    }
    c.odom.push_back({o.t + 0.0021, o});
  }
  for (int i = 0; i < 12; ++i) {  // joint states and foot contacts at 50 Hz
    JointState j;
    j.t = t0 + 0.02 * i + 0.0007;
    for (int n = 0; n < 12; ++n) {
      j.names.push_back("joint_" + std::to_string(n));
      j.position.push_back(0.1 * n + 0.001 * i);
      j.velocity.push_back(-0.01 * n);
      j.effort.push_back(2.0 * n + i);
    }
    c.joints.push_back({j.t + 0.0013, j});
    JointState f;
    f.t = j.t;
    f.names = {"FL", "FR", "RL", "RR"};
    f.position = {0, 0, 0, 0};
    f.effort = {static_cast<double>(i % 2), 1.0, 0.0, static_cast<double>((i + 1) % 2)};
    c.contacts.push_back({f.t + 0.0017, f});
  }
  for (int i = 0; i < 5; ++i) {
    StampedPose p;
    p.t = t0 + 0.05 * i + 0.0009;
    p.pose = Pose3(Eigen::Quaterniond(Eigen::AngleAxisd(-0.1 * i, Eigen::Vector3d::UnitX())),
                   Eigen::Vector3d(1.0 * i, 2.0, -0.5 * i));
    c.gt.push_back({p.t + 0.0019, p});
  }
  return c;
}

void writeContent(const std::string& path, const FixtureContent& c, fixtures::BagCompression comp) {
  fixtures::TestBagWriter w(path, comp);
  // Written per topic (not in time order): the reader must merge them by bag time.
  for (const auto& [bt, m] : c.clouds) w.writeCloud("/velodyne_points", bt, m);
  for (const auto& [bt, m] : c.imu) w.writeImu("/imu/data", bt, m);
  for (const auto& [bt, m] : c.odom) w.writeOdometry("/leg_odom", bt, m);
  for (const auto& [bt, m] : c.joints) w.writeJointState("/joint_states", bt, m);
  for (const auto& [bt, m] : c.contacts) w.writeJointState("/foot_contacts", bt, m);
  for (const auto& [bt, m] : c.gt) w.writePoseStamped("/ground_truth", bt, m);
  w.writeString("/chatter", 1000.05, "not read");
  w.close();
}

BagTopics fixtureTopics() {
  BagTopics t;
  t.lidar = "/velodyne_points";
  t.imu = "/imu/data";
  t.leg_odometry = "/leg_odom";
  t.joint_states = "joint_states";  // without the leading slash: matches too
  t.foot_contacts = "/foot_contacts";
  t.ground_truth = "/ground_truth";
  return t;
}

void expectPoseEq(const Pose3& a, const Pose3& b) {
  EXPECT_NEAR((a.t - b.t).norm(), 0.0, 1e-12);
  EXPECT_NEAR(a.q.angularDistance(b.q), 0.0, 1e-9);
}

class BagRoundTrip : public ::testing::TestWithParam<fixtures::BagCompression> {};

}  // namespace

TEST_P(BagRoundTrip, ValuesAndTimeOrderSurvive) {
  TempDir dir;
  const std::string path = (dir.path / "fixture.bag").string();
  const FixtureContent c = makeContent();
  writeContent(path, c, GetParam());

  std::vector<Scan> scans;
  std::vector<ImuSample> imu;
  std::vector<LegOdometry> odom;
  std::vector<JointState> joints, contacts;
  Trajectory gt;
  std::vector<Event> events;
  MeasurementSink sink;
  sink.on_scan = [&](const Scan& s) { scans.push_back(s), events.push_back({"scan", s.stamp, 0}); };
  sink.on_imu = [&](const ImuSample& s) { imu.push_back(s), events.push_back({"imu", s.t, 0}); };
  sink.on_leg_odometry = [&](const LegOdometry& o) { odom.push_back(o), events.push_back({"odom", o.t, 0}); };
  sink.on_joint_state = [&](const JointState& j) {
    joints.push_back(j), events.push_back({"joints", j.t, 0});
  };
  sink.on_foot_contacts = [&](const JointState& j) {
    contacts.push_back(j), events.push_back({"contacts", j.t, 0});
  };
  sink.on_ground_truth = [&](const StampedPose& p) { gt.push_back(p), events.push_back({"gt", p.t, 0}); };
  const BagReadStats stats = readBag(path, fixtureTopics(), sink);

  EXPECT_EQ(stats.scans, 3u);
  EXPECT_EQ(stats.imu, 60u);
  EXPECT_EQ(stats.leg_odometry, 12u);
  EXPECT_EQ(stats.joint_states, 12u);
  EXPECT_EQ(stats.foot_contacts, 12u);
  EXPECT_EQ(stats.ground_truth, 5u);
  EXPECT_EQ(stats.dropped_messages, 0u);
  EXPECT_EQ(stats.dropped_points, 0u);
  EXPECT_TRUE(stats.warnings.empty());

  // Time order: the delivery sequence equals the written messages sorted by bag time.
  std::vector<Event> expected;
  for (size_t k = 0; k < c.clouds.size(); ++k)
    expected.push_back({"scan", c.clouds[k].second.stamp - 0.05, c.clouds[k].first});  // earliest point
  for (const auto& [bt, m] : c.imu) expected.push_back({"imu", m.t, bt});
  for (const auto& [bt, m] : c.odom) expected.push_back({"odom", m.t, bt});
  for (const auto& [bt, m] : c.joints) expected.push_back({"joints", m.t, bt});
  for (const auto& [bt, m] : c.contacts) expected.push_back({"contacts", m.t, bt});
  for (const auto& [bt, m] : c.gt) expected.push_back({"gt", m.t, bt});
  std::sort(expected.begin(), expected.end(),
            [](const Event& a, const Event& b) { return a.bag_time < b.bag_time; });
  ASSERT_EQ(events.size(), expected.size());
  for (size_t i = 0; i < events.size(); ++i) {
    EXPECT_EQ(events[i].kind, expected[i].kind) << "event " << i;
    EXPECT_NEAR(events[i].t, expected[i].t, 1e-6) << "event " << i;
  }
  const auto [min_ev, max_ev] = std::minmax_element(expected.begin(), expected.end(),
                                                    [](const Event& a, const Event& b) { return a.t < b.t; });
  EXPECT_NEAR(stats.first_time, min_ev->t, 1e-6);
  EXPECT_NEAR(stats.last_time, max_ev->t, 1e-6);

  // Values.
  for (size_t k = 0; k < scans.size(); ++k) {
    const Scan& s = scans[k];
    EXPECT_TRUE(s.has_time);
    EXPECT_TRUE(s.has_ring);
    ASSERT_EQ(s.points.size(), 6u);
    const double earliest = -0.05;
    EXPECT_NEAR(s.stamp, c.clouds[k].second.stamp + earliest, 1e-6);
    for (int i = 0; i < 6; ++i) {
      const LidarPoint& p = s.points[static_cast<size_t>(i)];
      EXPECT_FLOAT_EQ(p.x, static_cast<float>(1.0 + i + 10.0 * static_cast<double>(k)));
      EXPECT_FLOAT_EQ(p.y, static_cast<float>(-2.0 * i));
      EXPECT_FLOAT_EQ(p.z, static_cast<float>(0.25 * i));
      EXPECT_FLOAT_EQ(p.intensity, static_cast<float>(7.0 * i));
      EXPECT_EQ(p.ring, i % 4);
      EXPECT_NEAR(p.time, c.cloud_point_times[k][static_cast<size_t>(i)] - earliest, 1e-6);
    }
  }
  for (size_t i = 0; i < imu.size(); ++i) {
    const ImuSample& want = c.imu[i].second;
    EXPECT_NEAR(imu[i].t, want.t, 1e-6);
    EXPECT_EQ(imu[i].acc, want.acc);
    EXPECT_EQ(imu[i].gyro, want.gyro);
    ASSERT_EQ(imu[i].orientation.has_value(), want.orientation.has_value()) << i;
    if (want.orientation) {
      EXPECT_NEAR(imu[i].orientation->angularDistance(*want.orientation), 0.0, 1e-9);
    }
  }
  for (size_t i = 0; i < odom.size(); ++i) {
    const LegOdometry& want = c.odom[i].second;
    EXPECT_NEAR(odom[i].t, want.t, 1e-6);
    expectPoseEq(odom[i].pose, want.pose);
    EXPECT_EQ(odom[i].linear_velocity, want.linear_velocity);
    EXPECT_EQ(odom[i].angular_velocity, want.angular_velocity);
    ASSERT_EQ(odom[i].covariance.has_value(), want.covariance.has_value()) << i;
    if (want.covariance) {
      EXPECT_EQ(*odom[i].covariance, *want.covariance);
    }
  }
  for (size_t i = 0; i < joints.size(); ++i) {
    EXPECT_NEAR(joints[i].t, c.joints[i].second.t, 1e-6);
    EXPECT_EQ(joints[i].names, c.joints[i].second.names);
    EXPECT_EQ(joints[i].position, c.joints[i].second.position);
    EXPECT_EQ(joints[i].velocity, c.joints[i].second.velocity);
    EXPECT_EQ(joints[i].effort, c.joints[i].second.effort);
    EXPECT_EQ(contacts[i].names, c.contacts[i].second.names);
    EXPECT_EQ(contacts[i].effort, c.contacts[i].second.effort);
    EXPECT_TRUE(contacts[i].velocity.empty());
  }
  for (size_t i = 0; i < gt.size(); ++i) {
    EXPECT_NEAR(gt[i].t, c.gt[i].second.t, 1e-6);
    expectPoseEq(gt[i].pose, c.gt[i].second.pose);
  }

  // readPoseTopic on the same bag returns the same ground truth.
  const Trajectory gt2 = readPoseTopic(path, "/ground_truth");
  ASSERT_EQ(gt2.size(), gt.size());
  for (size_t i = 0; i < gt.size(); ++i) EXPECT_EQ(gt2[i].t, gt[i].t);
  // Leg odometry (nav_msgs/Odometry) is a pose topic too.
  EXPECT_EQ(readPoseTopic(path, "/leg_odom").size(), 12u);

  // The summary sees every topic, its count and the cloud's fields.
  const BagSummary s = summarizeBag(path);
  EXPECT_EQ(s.topics.size(), 7u);
  const TopicSummary* lidar = findTopic(s, "/velodyne_points");
  ASSERT_NE(lidar, nullptr);
  EXPECT_EQ(lidar->type, "sensor_msgs/PointCloud2");
  EXPECT_EQ(lidar->count, 3u);
  EXPECT_NEAR(lidar->rate_hz, 10.0, 1e-6);
  EXPECT_EQ(lidar->point_fields,
            (std::vector<std::string>{"x:float32", "y:float32", "z:float32", "intensity:float32",
                                      "ring:uint16", "time:float32"}));
  EXPECT_EQ(findTopic(s, "/imu/data")->count, 60u);
  const char* want_comp = GetParam() == fixtures::BagCompression::kNone  ? "none"
                          : GetParam() == fixtures::BagCompression::kLz4 ? "lz4"
                                                                         : "bz2";
  EXPECT_EQ(s.compression, want_comp);
  EXPECT_EQ(s.compressed, GetParam() != fixtures::BagCompression::kNone);
}

INSTANTIATE_TEST_SUITE_P(Compressions, BagRoundTrip,
                         ::testing::Values(fixtures::BagCompression::kNone, fixtures::BagCompression::kLz4,
                                           fixtures::BagCompression::kBz2),
                         [](const auto& info) {
                           return info.param == fixtures::BagCompression::kNone  ? std::string("none")
                                  : info.param == fixtures::BagCompression::kLz4 ? std::string("lz4")
                                                                                 : std::string("bz2");
                         });

TEST(BagReaderFixture, NonFiniteSamplesAreDroppedWithOneWarningPerTopic) {
  TempDir dir;
  const std::string path = (dir.path / "nan.bag").string();
  {
    fixtures::TestBagWriter w(path);
    for (int i = 0; i < 10; ++i) {
      ImuSample s;
      s.t = 50.0 + 0.01 * i;
      s.acc = {0, 0, 9.8};
      if (i == 3 || i == 7) s.gyro.y() = std::numeric_limits<double>::quiet_NaN();
      if (i == 5) s.acc.x() = std::numeric_limits<double>::infinity();
      w.writeImu("/imu", s.t + 0.001, s);
      LegOdometry o;
      o.t = s.t;
      if (i == 4) o.pose.t.z() = std::numeric_limits<double>::quiet_NaN();
      w.writeOdometry("/odom", s.t + 0.002, o);
    }
    w.close();
  }
  BagTopics topics;
  topics.imu = "/imu";
  topics.leg_odometry = "/odom";
  std::vector<double> imu_times;
  MeasurementSink sink;
  sink.on_imu = [&](const ImuSample& s) { imu_times.push_back(s.t); };
  const BagReadStats stats = readBag(path, topics, sink);
  EXPECT_EQ(stats.imu, 7u);
  EXPECT_EQ(stats.leg_odometry, 9u);
  EXPECT_EQ(stats.dropped_messages, 4u);
  ASSERT_EQ(stats.warnings.size(), 2u);
  EXPECT_NE(stats.warnings[0].find("/imu"), std::string::npos);
  EXPECT_NE(stats.warnings[0].find("dropped 3"), std::string::npos);
  EXPECT_NE(stats.warnings[1].find("/odom"), std::string::npos);
  EXPECT_NE(stats.warnings[1].find("dropped 1"), std::string::npos);
  EXPECT_EQ(imu_times.size(), 7u);
  for (double t : imu_times) {
    EXPECT_GT(std::abs(t - 50.03), 1e-6);
    EXPECT_GT(std::abs(t - 50.05), 1e-6);
  }
}

TEST(BagReaderFixture, ZeroHeaderStampFallsBackToBagTimeWithWarning) {
  TempDir dir;
  const std::string path = (dir.path / "zero_stamp.bag").string();
  {
    fixtures::TestBagWriter w(path);
    for (int i = 0; i < 4; ++i) {
      ImuSample s;
      s.t = 0.0;  // driver left the stamp unset
      w.writeImu("/imu", 10.0 + i, s);
    }
    w.close();
  }
  BagTopics topics;
  topics.imu = "/imu";
  std::vector<double> times;
  MeasurementSink sink;
  sink.on_imu = [&](const ImuSample& s) { times.push_back(s.t); };
  const BagReadStats stats = readBag(path, topics, sink);
  ASSERT_EQ(times.size(), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(times[static_cast<size_t>(i)], 10.0 + i, 1e-9);
  ASSERT_EQ(stats.warnings.size(), 1u);
  EXPECT_NE(stats.warnings[0].find("zero header stamp"), std::string::npos);
}

TEST(BagReaderFixture, OneTopicMayServeTwoRoles) {
  TempDir dir;
  const std::string path = (dir.path / "two_roles.bag").string();
  {
    fixtures::TestBagWriter w(path);
    for (int i = 0; i < 5; ++i) {
      LegOdometry o;
      o.t = 20.0 + i;
      o.pose.t = {1.0 * i, 0, 0};
      w.writeOdometry("/odom", o.t, o);
    }
    w.close();
  }
  BagTopics topics;
  topics.leg_odometry = "/odom";
  topics.ground_truth = "/odom";
  std::vector<double> odom_x, gt_x;
  MeasurementSink sink;
  sink.on_leg_odometry = [&](const LegOdometry& o) { odom_x.push_back(o.pose.t.x()); };
  sink.on_ground_truth = [&](const StampedPose& p) { gt_x.push_back(p.pose.t.x()); };
  const BagReadStats stats = readBag(path, topics, sink);
  EXPECT_EQ(stats.leg_odometry, 5u);
  EXPECT_EQ(stats.ground_truth, 5u);
  EXPECT_EQ(odom_x, (std::vector<double>{0, 1, 2, 3, 4}));
  EXPECT_EQ(gt_x, odom_x);
}

// ---------------------------------------------------------------------------------------------------------
// `legslam info` on a bag with two PointCloud2 layouts.

namespace {

std::string runCommand(const std::string& cmd, int* exit_code) {
  FILE* pipe = ::popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (pipe && std::fgets(buf, sizeof(buf), pipe)) out += buf;
  const int status = pipe ? ::pclose(pipe) : -1;
  *exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

std::string infoFixture(const TempDir& dir) {
  const std::string path = (dir.path / "info.bag").string();
  fixtures::TestBagWriter w(path, fixtures::BagCompression::kLz4);
  for (int k = 0; k < 11; ++k) {
    test::CloudBuilder v(test::velodyneFields(), test::kVelodynePointStep);
    v.add({{"x", 1}, {"y", 2}, {"z", 3}, {"time", 0.01}});
    fixtures::RawCloud c;
    c.stamp = 100.0 + 0.1 * k;
    c.fields = v.fields();
    c.data = v.data();
    c.width = 1;
    c.point_step = c.row_step = v.pointStep();
    w.writeCloud("/velodyne_points", c.stamp + 0.1, c);
    fixtures::RawCloud plain;  // x y z only
    plain.stamp = c.stamp;
    plain.fields = {{"x", 0, kPointFloat32, 1}, {"y", 4, kPointFloat32, 1}, {"z", 8, kPointFloat32, 1}};
    plain.data.assign(12, 0);
    plain.width = 1;
    plain.point_step = plain.row_step = 12;
    w.writeCloud("/plain_points", c.stamp + 0.1, plain);
  }
  w.close();
  return path;
}

}  // namespace

TEST(InfoCommand, TextNamesFieldsAndTheirUse) {
  TempDir dir;
  const std::string path = infoFixture(dir);
  int rc = -1;
  const std::string out = runCommand(std::string(LEGSLAM_BINARY) + " info " + path, &rc);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find(path), std::string::npos) << out;
  EXPECT_NE(out.find("lz4"), std::string::npos);
  EXPECT_NE(out.find("x:float32 y:float32 z:float32 intensity:float32 ring:uint16 time:float32"),
            std::string::npos);
  EXPECT_NE(out.find("time (float32), seconds relative to the header stamp"), std::string::npos) << out;
  EXPECT_NE(out.find("ring (uint16)"), std::string::npos);
  EXPECT_NE(out.find("time field missing: deskewing off"), std::string::npos);
  EXPECT_NE(out.find("ring missing: computed from elevation"), std::string::npos);
  EXPECT_NE(out.find("10.0 Hz"), std::string::npos);
}

TEST(InfoCommand, JsonMatchesTheLibrarySummary) {
  TempDir dir;
  const std::string path = infoFixture(dir);
  int rc = -1;
  const std::string out = runCommand(std::string(LEGSLAM_BINARY) + " info --json " + path, &rc);
  ASSERT_EQ(rc, 0) << out;
  const nlohmann::json j = nlohmann::json::parse(out);
  const BagSummary s = summarizeBag(path);
  EXPECT_EQ(j["path"], path);
  EXPECT_EQ(j["compression"], "lz4");
  EXPECT_EQ(j["compressed"], true);
  EXPECT_EQ(j["messages"].get<size_t>(), s.messages);
  EXPECT_DOUBLE_EQ(j["duration"].get<double>(), s.duration);
  ASSERT_EQ(j["topics"].size(), 2u);
  for (const auto& t : j["topics"]) {
    EXPECT_EQ(t["count"], 11);
    EXPECT_NEAR(t["rate_hz"].get<double>(), 10.0, 1e-6);
    if (t["name"] == "/velodyne_points") {
      EXPECT_EQ(t["time_field"], "time (float32)");
      EXPECT_EQ(t["ring_field"], "ring (uint16)");
      EXPECT_EQ(t["point_fields"].size(), 6u);
      EXPECT_EQ(t["point_fields"][4]["offset"], 20);
    } else {
      EXPECT_TRUE(t["time_field"].is_null());
      EXPECT_TRUE(t["ring_field"].is_null());
      EXPECT_EQ(t["xyz_ok"], true);
    }
  }
}
