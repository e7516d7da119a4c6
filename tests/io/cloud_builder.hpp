#pragma once
// Test helper: packs point values into a PointCloud2-style byte buffer for a given field layout, writing
// each value in the field's datatype and byte order, independently of the decoder under test.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "legslam/io/pointcloud2.hpp"

namespace legslam::io::test {

class CloudBuilder {
 public:
  CloudBuilder(std::vector<PointFieldDesc> fields, uint32_t point_step, bool big_endian = false)
      : fields_(std::move(fields)), point_step_(point_step), big_endian_(big_endian) {}

  /// Appends one point; fields missing from `values` stay zero, padding bytes get 0xAB.
  void add(const std::map<std::string, double>& values) {
    const size_t base = data_.size();
    data_.resize(base + point_step_, 0xAB);
    for (const auto& f : fields_) {
      const auto it = values.find(f.name);
      const double v = it == values.end() ? 0.0 : it->second;
      store(&data_[base + f.offset], f.datatype, v);
    }
    ++count_;
  }

  const std::vector<PointFieldDesc>& fields() const { return fields_; }
  const std::vector<uint8_t>& data() const { return data_; }
  uint32_t width() const { return count_; }
  uint32_t pointStep() const { return point_step_; }
  uint32_t rowStep() const { return point_step_ * count_; }
  bool bigEndian() const { return big_endian_; }

 private:
  template <typename T>
  void put(uint8_t* p, T v) const {
    uint8_t b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (big_endian_) std::reverse(b, b + sizeof(T));
    std::memcpy(p, b, sizeof(T));
  }
  void store(uint8_t* p, uint8_t type, double v) const {
    switch (type) {
      case kPointInt8:
        put(p, static_cast<int8_t>(v));
        break;
      case kPointUint8:
        put(p, static_cast<uint8_t>(v));
        break;
      case kPointInt16:
        put(p, static_cast<int16_t>(v));
        break;
      case kPointUint16:
        put(p, static_cast<uint16_t>(v));
        break;
      case kPointInt32:
        put(p, static_cast<int32_t>(v));
        break;
      case kPointUint32:
        put(p, static_cast<uint32_t>(v));
        break;
      case kPointFloat32:
        put(p, static_cast<float>(v));
        break;
      case kPointFloat64:
        put(p, v);
        break;
      default:
        throw std::logic_error("CloudBuilder: unknown datatype");
    }
  }

  std::vector<PointFieldDesc> fields_;
  uint32_t point_step_;
  bool big_endian_;
  std::vector<uint8_t> data_;
  uint32_t count_ = 0;
};

/// The velodyne_pointcloud PointXYZIRT layout (x y z, 4 bytes padding, intensity, ring, 2 bytes, time).
inline std::vector<PointFieldDesc> velodyneFields() {
  return {{"x", 0, kPointFloat32, 1},          {"y", 4, kPointFloat32, 1},    {"z", 8, kPointFloat32, 1},
          {"intensity", 16, kPointFloat32, 1}, {"ring", 20, kPointUint16, 1}, {"time", 24, kPointFloat32, 1}};
}
constexpr uint32_t kVelodynePointStep = 32;

}  // namespace legslam::io::test
