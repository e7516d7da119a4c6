// Bad input: every case must end in a legslam::Error whose message names the file, topic or field, and
// never in a crash, a hang or a foreign exception type.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include "io/cloud_builder.hpp"
#include "legslam/core/error.hpp"
#include "legslam/io/bag_reader.hpp"
#include "legslam/io/pointcloud2.hpp"
#include "legslam/io/testing/bag_fixtures.hpp"

namespace fs = std::filesystem;
using namespace legslam;
using namespace legslam::io;

namespace {

const std::string kRosExample = std::string(LEGSLAM_DATA_DIR) + "/rosbag/ROS_example.bag";

struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() / ("legslam_bad_input_" + std::to_string(::getpid()) + "_" +
                                        std::to_string(reinterpret_cast<uintptr_t>(this)));
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string file(const std::string& name) const { return (path / name).string(); }
};

std::vector<char> readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void writeBytes(const std::string& path, const std::vector<char>& bytes) {
  std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// Runs f and returns the legslam::Error message; fails the test for no exception or another type.
std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "foreign exception: " << e.what();
    return "";
  } catch (...) {
    ADD_FAILURE() << "unknown exception";
    return "";
  }
  ADD_FAILURE() << "no exception";
  return "";
}

#define EXPECT_HAS(haystack, needle) EXPECT_NE((haystack).find(needle), std::string::npos) << (haystack)

BagTopics gtTopics(const std::string& topic = "groundtruth") {
  BagTopics t;
  t.ground_truth = topic;
  return t;
}

// The three bag entry points on one file, each must fail with a message containing every needle.
void expectAllEntryPointsFail(const std::string& path, const std::vector<std::string>& needles) {
  const std::array<std::string, 3> messages = {
      errorOf([&] { summarizeBag(path); }), errorOf([&] { readPoseTopic(path, "groundtruth"); }),
      errorOf([&] { readBag(path, gtTopics(), MeasurementSink{}); })};
  for (const auto& m : messages)
    for (const auto& n : needles) EXPECT_HAS(m, n);
}

// A small bag with a PointCloud2 topic carrying `cloud`.
std::string cloudBag(const TempDir& dir, const std::string& name, const fixtures::RawCloud& cloud) {
  const std::string path = dir.file(name);
  fixtures::TestBagWriter w(path);
  w.writeCloud("/points", 10.0, cloud);
  w.close();
  return path;
}

}  // namespace

TEST(BadInput, MissingFile) {
  const std::string path = "/nonexistent/dir/run_2024.bag";
  expectAllEntryPointsFail(path, {path, "cannot be opened"});
}

TEST(BadInput, EmptyFileAndDirectory) {
  TempDir dir;
  const std::string empty = dir.file("empty.bag");
  writeBytes(empty, {});
  expectAllEntryPointsFail(empty, {empty, "not a ROS1 bag"});
  expectAllEntryPointsFail(dir.path.string(), {dir.path.string(), "directory"});
}

TEST(BadInput, TextFileIsNotABag) {
  TempDir dir;
  const std::string path = dir.file("notes.bag");
  std::ofstream(path) << "this is a text file, not a rosbag\n";
  expectAllEntryPointsFail(path, {path, "not a ROS1 bag"});
}

TEST(BadInput, TruncatedBag) {
  TempDir dir;
  const std::string path = dir.file("half.bag");
  auto bytes = readBytes(kRosExample);
  ASSERT_GT(bytes.size(), 1000000u);
  bytes.resize(bytes.size() / 2);
  writeBytes(path, bytes);
  expectAllEntryPointsFail(path, {path, "truncated"});
}

TEST(BadInput, CorruptBag) {
  TempDir dir;
  const std::string path = dir.file("corrupt.bag");
  auto bytes = readBytes(kRosExample);
  for (size_t i = 0; i < 64; ++i) bytes[bytes.size() / 2 + i] ^= static_cast<char>(0xFF);
  writeBytes(path, bytes);
  expectAllEntryPointsFail(path, {path, "corrupt"});
}

TEST(BadInput, UnindexedBag) {
  TempDir dir;
  const std::string path = dir.file("unindexed.bag");
  auto bytes = readBytes(kRosExample);
  const std::string key = "index_pos=";
  const auto it = std::search(bytes.begin(), bytes.begin() + 4096, key.begin(), key.end());
  ASSERT_NE(it, bytes.begin() + 4096);
  std::fill(it + static_cast<std::ptrdiff_t>(key.size()), it + static_cast<std::ptrdiff_t>(key.size()) + 8,
            0);
  writeBytes(path, bytes);
  expectAllEntryPointsFail(path, {path, "not indexed", "reindex"});
}

TEST(BadInput, ConfiguredTopicNotInBag) {
  BagTopics topics;
  topics.imu = "/imu/data";
  const std::string m = errorOf([&] { readBag(kRosExample, topics, MeasurementSink{}); });
  EXPECT_HAS(m, kRosExample);
  EXPECT_HAS(m, "/imu/data");
  EXPECT_HAS(m, "not in the bag");
  EXPECT_HAS(m, "groundtruth");  // lists what is there
  const std::string m2 = errorOf([&] { readPoseTopic(kRosExample, "/vicon/base"); });
  EXPECT_HAS(m2, "/vicon/base");
  EXPECT_HAS(m2, kRosExample);
}

TEST(BadInput, OptionalLegOdometryTopicMayBeAbsentButNotMistyped) {
  BagTopics topics;
  topics.ground_truth = "groundtruth";
  topics.leg_odometry = "/leg_odom";
  topics.leg_odometry_optional = true;
  size_t poses = 0;
  MeasurementSink sink;
  sink.on_ground_truth = [&](const StampedPose&) { ++poses; };
  const BagReadStats stats = readBag(kRosExample, topics, sink);
  EXPECT_EQ(stats.missing_optional, std::vector<std::string>{"/leg_odom"});
  EXPECT_EQ(stats.leg_odometry, 0u);
  EXPECT_GT(poses, 0u);
  // Present (the leading '/' does not matter) but of another type: still an error.
  topics.leg_odometry = "/groundtruth";
  const std::string m = errorOf([&] { readBag(kRosExample, topics, MeasurementSink{}); });
  EXPECT_HAS(m, "geometry_msgs/PoseStamped");
  EXPECT_HAS(m, "nav_msgs/Odometry");
}

TEST(BadInput, TopicWithWrongType) {
  BagTopics topics;
  topics.imu = "groundtruth";
  const std::string m = errorOf([&] { readBag(kRosExample, topics, MeasurementSink{}); });
  EXPECT_HAS(m, kRosExample);
  EXPECT_HAS(m, "groundtruth");
  EXPECT_HAS(m, "geometry_msgs/PoseStamped");
  EXPECT_HAS(m, "sensor_msgs/Imu");
  TempDir dir;
  const std::string path = dir.file("string.bag");
  {
    fixtures::TestBagWriter w(path);
    w.writeString("/chatter", 5.0, "hello");
  }
  const std::string m2 = errorOf([&] { readPoseTopic(path, "/chatter"); });
  EXPECT_HAS(m2, "/chatter");
  EXPECT_HAS(m2, "std_msgs/String");
}

TEST(BadInput, PointCloud2WithoutXyz) {
  test::CloudBuilder b(
      {{"x", 0, kPointFloat32, 1}, {"y", 4, kPointFloat32, 1}, {"intensity", 8, kPointFloat32, 1}}, 12);
  b.add({{"x", 1}, {"y", 2}, {"intensity", 3}});
  const std::string m = errorOf([&] {
    decodePointCloud2(b.fields(), b.data().data(), b.data().size(), 1, 1, 12, 12, false, 0.0,
                      "cam.bag topic /p");
  });
  EXPECT_HAS(m, "cam.bag topic /p");
  EXPECT_HAS(m, "'z'");
  // Through a bag: the message names the bag file and topic.
  TempDir dir;
  fixtures::RawCloud cloud;
  cloud.fields = b.fields();
  cloud.data = b.data();
  cloud.width = 1;
  cloud.point_step = cloud.row_step = 12;
  const std::string path = cloudBag(dir, "no_z.bag", cloud);
  BagTopics topics;
  topics.lidar = "/points";
  const std::string m2 = errorOf([&] { readBag(path, topics, MeasurementSink{}); });
  EXPECT_HAS(m2, path);
  EXPECT_HAS(m2, "/points");
  EXPECT_HAS(m2, "'z'");
}

TEST(BadInput, PointStepSmallerThanFields) {
  // Velodyne fields reach byte 28, but point_step claims 16.
  fixtures::RawCloud cloud;
  cloud.fields = test::velodyneFields();
  cloud.width = 2;
  cloud.point_step = 16;
  cloud.row_step = 32;
  cloud.data.assign(32, 0);
  const std::string m = errorOf([&] {
    decodePointCloud2(cloud.fields, cloud.data.data(), cloud.data.size(), cloud.width, 1, cloud.point_step,
                      cloud.row_step, false, 0.0, "src");
  });
  EXPECT_HAS(m, "'intensity'");
  EXPECT_HAS(m, "point_step 16");
  TempDir dir;
  const std::string path = cloudBag(dir, "short_step.bag", cloud);
  BagTopics topics;
  topics.lidar = "/points";
  const std::string m2 = errorOf([&] { readBag(path, topics, MeasurementSink{}); });
  EXPECT_HAS(m2, path);
  EXPECT_HAS(m2, "/points");
  EXPECT_HAS(m2, "point_step");
}

TEST(BadInput, NaNPointsAreDroppedAndCounted) {
  test::CloudBuilder b(test::velodyneFields(), test::kVelodynePointStep);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int i = 0; i < 10; ++i)
    b.add({{"x", i % 3 == 0 ? nan : 1.0}, {"y", 2.0}, {"z", 3.0}, {"time", 0.01 * i}});
  fixtures::RawCloud cloud;
  cloud.stamp = 20.0;
  cloud.fields = b.fields();
  cloud.data = b.data();
  cloud.width = b.width();
  cloud.point_step = b.pointStep();
  cloud.row_step = b.rowStep();
  TempDir dir;
  const std::string path = dir.file("nan_points.bag");
  {
    fixtures::TestBagWriter w(path);
    w.writeCloud("/points", 20.1, cloud);
    w.writeCloud("/points", 20.2, cloud);
  }
  BagTopics topics;
  topics.lidar = "/points";
  std::vector<size_t> sizes;
  MeasurementSink sink;
  sink.on_scan = [&](const Scan& s) { sizes.push_back(s.points.size()); };
  const BagReadStats stats = readBag(path, topics, sink);
  EXPECT_EQ(sizes, (std::vector<size_t>{6, 6}));  // points 0, 3, 6, 9 are NaN
  EXPECT_EQ(stats.dropped_points, 8u);
  EXPECT_EQ(stats.scans, 2u);
  EXPECT_EQ(stats.dropped_messages, 0u);
}

TEST(BadInput, CallbackExceptionsPassThroughUnchanged) {
  // An exception thrown by the caller's sink is the caller's, not a bag error.
  MeasurementSink sink;
  sink.on_ground_truth = [](const StampedPose&) { throw std::out_of_range("from the sink"); };
  EXPECT_THROW(readBag(kRosExample, gtTopics(), sink), std::out_of_range);
}

TEST(BadInput, RandomCorruptionsOfSmallBagsNeverCrash) {
  // Byte flips, inverted blocks and truncations of small bags (uncompressed, lz4, bz2): reading either
  // succeeds or throws legslam::Error.
  TempDir dir;
  std::mt19937 rng(2024);
  for (auto comp :
       {fixtures::BagCompression::kNone, fixtures::BagCompression::kLz4, fixtures::BagCompression::kBz2}) {
    const std::string base = dir.file("base.bag");
    {
      fixtures::TestBagWriter w(base, comp);
      for (int k = 0; k < 5; ++k) {
        fixtures::RawCloud c;
        c.stamp = 100 + 0.1 * k;
        c.fields = {{"x", 0, kPointFloat32, 1}, {"y", 4, kPointFloat32, 1}, {"z", 8, kPointFloat32, 1}};
        c.width = 20;
        c.point_step = 12;
        c.row_step = 240;
        c.data.assign(240, 0x11);
        w.writeCloud("/points", c.stamp + 0.1, c);
        for (int i = 0; i < 10; ++i) {
          ImuSample s;
          s.t = c.stamp + 0.01 * i;
          w.writeImu("/imu", s.t + 0.001, s);
        }
      }
    }
    const auto original = readBytes(base);
    size_t errors = 0;
    for (int trial = 0; trial < 30; ++trial) {
      auto bytes = original;
      const int mode = static_cast<int>(rng() % 3);
      if (mode == 0) {
        for (int i = 0; i < 3; ++i) bytes[rng() % bytes.size()] = static_cast<char>(rng());
      } else if (mode == 1) {
        const size_t at = rng() % bytes.size();
        for (size_t i = at; i < std::min(bytes.size(), at + 48); ++i) bytes[i] ^= static_cast<char>(0xFF);
      } else {
        bytes.resize(rng() % bytes.size());
      }
      const std::string path = dir.file("fuzzed.bag");
      writeBytes(path, bytes);
      BagTopics topics;
      topics.lidar = "/points";
      topics.imu = "/imu";
      bool threw = false;
      try {
        summarizeBag(path);
        readBag(path, topics, MeasurementSink{});
      } catch (const Error& e) {
        threw = true;
        ++errors;
        EXPECT_HAS(std::string(e.what()), path);
      }
      if (mode == 2) {
        EXPECT_TRUE(threw) << "a truncated bag must be rejected (trial " << trial << ")";
      }
    }
    EXPECT_GT(errors, 10u);
  }
}

TEST(BadInput, InfoOnMissingFileExitsOneWithOneLine) {
  const std::string cmd = std::string(LEGSLAM_BINARY) + " info /nonexistent/missing.bag 2>&1 1>/dev/null";
  FILE* pipe = ::popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string err;
  char buf[512];
  while (std::fgets(buf, sizeof(buf), pipe)) err += buf;
  const int status = ::pclose(pipe);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_HAS(err, "/nonexistent/missing.bag");
}
