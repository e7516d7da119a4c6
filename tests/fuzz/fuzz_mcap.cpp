// Fuzz target: a ROS 2 recording as one MCAP file, read as legslam reads any recording: summarizeBag (every
// record, chunk and message) and then readBag with each role's topic taken from the summary, so that the
// messages are CDR-decoded and converted. Any input must either be read or throw legslam::Error;
// everything else (crash, other exception, sanitizer report) is a bug.
#include <cstdint>
#include <string>

#include "fuzz_input_file.hpp"
#include "legslam/core/error.hpp"
#include "legslam/io/bag_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const legslam::fuzz::InputFile file(data, size);
  if (!file.ok()) return 0;
  try {
    const legslam::io::BagSummary s = legslam::io::summarizeBag(file.path());
    legslam::io::BagTopics topics{"", "", "", "", "", "", ""};
    for (const auto& t : s.topics) {
      if (t.type == "sensor_msgs/PointCloud2") topics.lidar = t.name;
      if (t.type == "sensor_msgs/Imu") topics.imu = t.name;
      if (t.type == "nav_msgs/Odometry") (topics.leg_odometry.empty() ? topics.leg_odometry : topics.ground_truth) = t.name;
      if (t.type == "sensor_msgs/JointState") (topics.joint_states.empty() ? topics.joint_states : topics.foot_contacts) = t.name;
      if (t.type == "sensor_msgs/NavSatFix") topics.gnss = t.name;
    }
    size_t points = 0;
    legslam::io::MeasurementSink sink;
    sink.on_scan = [&](legslam::Scan&& scan) { points += scan.points.size(); };
    const legslam::io::BagReadStats stats = legslam::io::readBag(file.path(), topics, sink);
    if (stats.scans > s.messages) __builtin_trap();
  } catch (const legslam::Error&) {
  }
  return 0;
}
