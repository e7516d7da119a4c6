#pragma once
// Conversions between ROS1 message pieces and legslam's ROS-free io types. Private to legslam_io (ROS
// headers stay out of public headers).
#include <sensor_msgs/PointField.h>

#include <vector>

#include "legslam/io/pointcloud2.hpp"

namespace legslam::io::detail {

inline std::vector<PointFieldDesc> toFieldDescs(const std::vector<sensor_msgs::PointField>& fields) {
  std::vector<PointFieldDesc> out;
  out.reserve(fields.size());
  for (const auto& f : fields) out.push_back({f.name, f.offset, f.datatype, f.count});
  return out;
}

inline std::vector<sensor_msgs::PointField> toRosFields(const std::vector<PointFieldDesc>& fields) {
  std::vector<sensor_msgs::PointField> out;
  out.reserve(fields.size());
  for (const auto& f : fields) {
    sensor_msgs::PointField p;
    p.name = f.name;
    p.offset = f.offset;
    p.datatype = f.datatype;
    p.count = f.count;
    out.push_back(p);
  }
  return out;
}

}  // namespace legslam::io::detail
