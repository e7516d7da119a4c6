#pragma once
// readBag, readPoseTopic and summarizeBag for ROS 2 recordings (rosbag2_recording.hpp): the same roles,
// types, conversions and errors as for ROS 1 bags, with the messages decoded from CDR. bag_reader.cpp calls
// these when isRosbag2(path). Private to legslam_io.
#include <string>

#include "legslam/io/bag_reader.hpp"

namespace legslam::io::detail {

bool isRosbag2(const std::string& path);
BagReadStats readRosbag2(const std::string& path, const BagTopics& topics, const MeasurementSink& sink);
Trajectory readRosbag2PoseTopic(const std::string& path, const std::string& topic);
BagSummary summarizeRosbag2(const std::string& path);

}  // namespace legslam::io::detail
