#pragma once
// A sensor_msgs/PointCloud2 read from a bag without copying its point data. Deserializing the ROS message
// zero-fills and then copies the whole data array (half a megabyte per 16 x 1800 scan) only for the decoder to
// read it once more; this type keeps a pointer into the bag's read buffer instead. The pointer is valid until
// the bag reads its next message, so the cloud is decoded at once. Private to legslam_io.
#include <ros/message_traits.h>
#include <ros/serialization.h>
#include <sensor_msgs/PointCloud2.h>

#include <cstdint>
#include <vector>

namespace legslam::io::detail {

struct BorrowedPointCloud2 {
  std_msgs::Header header;
  uint32_t height = 0;
  uint32_t width = 0;
  std::vector<sensor_msgs::PointField> fields;
  uint8_t is_bigendian = 0;
  uint32_t point_step = 0;
  uint32_t row_step = 0;
  const uint8_t* data = nullptr;  ///< into the bag's buffer: read it before the bag's next message
  uint32_t data_size = 0;
  uint8_t is_dense = 0;
};

}  // namespace legslam::io::detail

namespace ros {
namespace message_traits {
// The same message on the wire: rosbag instantiates it from PointCloud2 connections (it compares the md5sum).
template <>
struct MD5Sum<legslam::io::detail::BorrowedPointCloud2> {
  static const char* value() { return MD5Sum<sensor_msgs::PointCloud2>::value(); }
  static const char* value(const legslam::io::detail::BorrowedPointCloud2&) { return value(); }
};
template <>
struct DataType<legslam::io::detail::BorrowedPointCloud2> {
  static const char* value() { return DataType<sensor_msgs::PointCloud2>::value(); }
  static const char* value(const legslam::io::detail::BorrowedPointCloud2&) { return value(); }
};
template <>
struct Definition<legslam::io::detail::BorrowedPointCloud2> {
  static const char* value() { return Definition<sensor_msgs::PointCloud2>::value(); }
  static const char* value(const legslam::io::detail::BorrowedPointCloud2&) { return value(); }
};
}  // namespace message_traits

namespace serialization {
// Reads the fields in the message's wire order; the data array is borrowed (advance() checks its length
// against the message, as the vector's read does).
template <>
struct Serializer<legslam::io::detail::BorrowedPointCloud2> {
  template <typename Stream>
  inline static void read(Stream& stream, legslam::io::detail::BorrowedPointCloud2& m) {
    stream.next(m.header);
    stream.next(m.height);
    stream.next(m.width);
    stream.next(m.fields);
    stream.next(m.is_bigendian);
    stream.next(m.point_step);
    stream.next(m.row_step);
    stream.next(m.data_size);
    m.data = stream.advance(m.data_size);
    stream.next(m.is_dense);
  }
};
}  // namespace serialization
}  // namespace ros
