#include "ros2_messages.hpp"

#include "cdr_reader.hpp"

namespace legslam::io::detail {
namespace {

void read(CdrReader& r, ros::Time& t) {
  const int32_t sec = r.i32();
  const uint32_t nsec = r.u32();
  t.sec = static_cast<uint32_t>(sec);
  t.nsec = nsec;
}
void read(CdrReader& r, std_msgs::Header& h) {
  h.seq = 0;
  read(r, h.stamp);
  h.frame_id = r.string();
}
template <class V>
void readXyz(CdrReader& r, V& v) {
  v.x = r.f64();
  v.y = r.f64();
  v.z = r.f64();
}
void read(CdrReader& r, geometry_msgs::Quaternion& q) {
  readXyz(r, q);
  q.w = r.f64();
}
void read(CdrReader& r, geometry_msgs::Pose& p) {
  readXyz(r, p.position);
  read(r, p.orientation);
}
void read(CdrReader& r, geometry_msgs::PoseWithCovariance& p) {
  read(r, p.pose);
  r.f64Array<36>(p.covariance);
}
void read(CdrReader& r, geometry_msgs::TwistWithCovariance& t) {
  readXyz(r, t.twist.linear);
  readXyz(r, t.twist.angular);
  r.f64Array<36>(t.covariance);
}

}  // namespace

void decodeCdr(const uint8_t* data, size_t size, BorrowedPointCloud2& out) {
  CdrReader r(data, size);
  read(r, out.header);
  out.height = r.u32();
  out.width = r.u32();
  out.fields.resize(r.count(9));
  for (sensor_msgs::PointField& f : out.fields) {
    f.name = r.string();
    f.offset = r.u32();
    f.datatype = r.u8();
    f.count = r.u32();
  }
  out.is_bigendian = r.u8();
  out.point_step = r.u32();
  out.row_step = r.u32();
  out.data_size = r.count(1);
  out.data = r.bytes(out.data_size);
  out.is_dense = r.u8();
}

void decodeCdr(const uint8_t* data, size_t size, sensor_msgs::Imu& out) {
  CdrReader r(data, size);
  read(r, out.header);
  read(r, out.orientation);
  r.f64Array<9>(out.orientation_covariance);
  readXyz(r, out.angular_velocity);
  r.f64Array<9>(out.angular_velocity_covariance);
  readXyz(r, out.linear_acceleration);
  r.f64Array<9>(out.linear_acceleration_covariance);
}

void decodeCdr(const uint8_t* data, size_t size, sensor_msgs::JointState& out) {
  CdrReader r(data, size);
  read(r, out.header);
  out.name = r.stringSequence();
  out.position = r.f64Sequence();
  out.velocity = r.f64Sequence();
  out.effort = r.f64Sequence();
}

void decodeCdr(const uint8_t* data, size_t size, sensor_msgs::NavSatFix& out) {
  CdrReader r(data, size);
  read(r, out.header);
  out.status.status = r.i8();
  out.status.service = r.u16();
  out.latitude = r.f64();
  out.longitude = r.f64();
  out.altitude = r.f64();
  r.f64Array<9>(out.position_covariance);
  out.position_covariance_type = r.u8();
}

void decodeCdr(const uint8_t* data, size_t size, nav_msgs::Odometry& out) {
  CdrReader r(data, size);
  read(r, out.header);
  out.child_frame_id = r.string();
  read(r, out.pose);
  read(r, out.twist);
}

void decodeCdr(const uint8_t* data, size_t size, geometry_msgs::PoseStamped& out) {
  CdrReader r(data, size);
  read(r, out.header);
  read(r, out.pose);
}

void decodeCdr(const uint8_t* data, size_t size, geometry_msgs::PoseWithCovarianceStamped& out) {
  CdrReader r(data, size);
  read(r, out.header);
  read(r, out.pose);
}

void decodeCdr(const uint8_t* data, size_t size, tf2_msgs::TFMessage& out) {
  CdrReader r(data, size);
  out.transforms.resize(r.count(4 * 8));
  for (geometry_msgs::TransformStamped& t : out.transforms) {
    read(r, t.header);
    t.child_frame_id = r.string();
    readXyz(r, t.transform.translation);
    read(r, t.transform.rotation);
  }
}

}  // namespace legslam::io::detail
