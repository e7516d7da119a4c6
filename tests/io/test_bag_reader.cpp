// Reading real ROS1 bags (evo's example bags) and round trips through bags written with rosbag::Bag.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "legslam/core/error.hpp"
#include "legslam/io/bag_reader.hpp"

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
