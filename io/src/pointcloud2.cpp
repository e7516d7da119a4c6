#include "legslam/io/pointcloud2.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "legslam/core/error.hpp"

namespace legslam::io {
namespace {

constexpr bool kHostIsBigEndian = (__BYTE_ORDER__ == __ORDER_BIG_ENDIAN__);

template <typename T>
T loadValue(const uint8_t* p, bool swap) {
  uint8_t bytes[sizeof(T)];
  std::memcpy(bytes, p, sizeof(T));
  if (swap) std::reverse(bytes, bytes + sizeof(T));
  T v;
  std::memcpy(&v, bytes, sizeof(T));
  return v;
}

double loadAsDouble(const uint8_t* p, uint8_t datatype, bool swap) {
  switch (datatype) {
    case kPointInt8:
      return static_cast<double>(static_cast<int8_t>(*p));
    case kPointUint8:
      return static_cast<double>(*p);
    case kPointInt16:
      return loadValue<int16_t>(p, swap);
    case kPointUint16:
      return loadValue<uint16_t>(p, swap);
    case kPointInt32:
      return loadValue<int32_t>(p, swap);
    case kPointUint32:
      return loadValue<uint32_t>(p, swap);
    case kPointFloat32:
      return loadValue<float>(p, swap);
    case kPointFloat64:
      return loadValue<double>(p, swap);
    default:
      return std::numeric_limits<double>::quiet_NaN();
  }
}

bool isFloatType(uint8_t datatype) { return datatype == kPointFloat32 || datatype == kPointFloat64; }

int findField(const std::vector<PointFieldDesc>& fields, const char* name) {
  for (size_t i = 0; i < fields.size(); ++i)
    if (fields[i].name == name) return static_cast<int>(i);
  return -1;
}

int findFirstField(const std::vector<PointFieldDesc>& fields, std::initializer_list<const char*> names,
                   const char** chosen = nullptr) {
  for (const char* n : names) {
    const int i = findField(fields, n);
    if (i >= 0) {
      if (chosen) *chosen = n;
      return i;
    }
  }
  return -1;
}

}  // namespace

size_t pointFieldTypeSize(uint8_t datatype) {
  switch (datatype) {
    case kPointInt8:
    case kPointUint8:
      return 1;
    case kPointInt16:
    case kPointUint16:
      return 2;
    case kPointInt32:
    case kPointUint32:
    case kPointFloat32:
      return 4;
    case kPointFloat64:
      return 8;
    default:
      return 0;
  }
}

std::string pointFieldTypeName(uint8_t datatype) {
  switch (datatype) {
    case kPointInt8:
      return "int8";
    case kPointUint8:
      return "uint8";
    case kPointInt16:
      return "int16";
    case kPointUint16:
      return "uint16";
    case kPointInt32:
      return "int32";
    case kPointUint32:
      return "uint32";
    case kPointFloat32:
      return "float32";
    case kPointFloat64:
      return "float64";
    default:
      return "unknown(" + std::to_string(datatype) + ")";
  }
}

PointFieldRoles selectPointFields(const std::vector<PointFieldDesc>& fields) {
  PointFieldRoles r;
  r.x = findField(fields, "x");
  r.y = findField(fields, "y");
  r.z = findField(fields, "z");
  r.intensity = findFirstField(fields, {"intensity", "i", "reflectivity"});
  r.ring = findFirstField(fields, {"ring", "channel", "laser_id"});
  const char* time_name = nullptr;
  r.time = findFirstField(fields, {"time", "t", "timestamp", "time_stamp", "offset_time"}, &time_name);
  if (r.time >= 0) {
    const bool absolute =
        std::strcmp(time_name, "timestamp") == 0 || std::strcmp(time_name, "time_stamp") == 0;
    const bool seconds = isFloatType(fields[r.time].datatype);
    if (absolute)
      r.time_kind = seconds ? PointTimeKind::kAbsoluteSeconds : PointTimeKind::kAbsoluteNanoseconds;
    else
      r.time_kind = seconds ? PointTimeKind::kRelativeSeconds : PointTimeKind::kRelativeNanoseconds;
  }
  return r;
}

std::string describePointTimeKind(PointTimeKind kind) {
  switch (kind) {
    case PointTimeKind::kNone:
      return "no per-point time";
    case PointTimeKind::kRelativeSeconds:
      return "seconds relative to the header stamp";
    case PointTimeKind::kRelativeNanoseconds:
      return "nanoseconds relative to the header stamp";
    case PointTimeKind::kAbsoluteSeconds:
      return "absolute seconds";
    case PointTimeKind::kAbsoluteNanoseconds:
      return "absolute nanoseconds";
  }
  return "?";
}

Scan decodePointCloud2(const std::vector<PointFieldDesc>& fields, const uint8_t* data, size_t data_size,
                       uint32_t width, uint32_t height, uint32_t point_step, uint32_t row_step,
                       bool is_bigendian, double header_stamp, const std::string& source,
                       size_t* dropped_points) {
  // Validate the layout before touching any byte.
  for (const PointFieldDesc& f : fields) {
    const size_t elem = pointFieldTypeSize(f.datatype);
    if (elem == 0)
      throw Error(source + ": point field '" + f.name + "' has unknown datatype " +
                  std::to_string(f.datatype) + " (expected a sensor_msgs/PointField code 1..8)");
    const uint64_t end = uint64_t{f.offset} + uint64_t{elem} * std::max<uint32_t>(f.count, 1);
    if (end > point_step)
      throw Error(source + ": point field '" + f.name + "' (offset " + std::to_string(f.offset) + ", " +
                  pointFieldTypeName(f.datatype) + " x" + std::to_string(std::max<uint32_t>(f.count, 1)) +
                  ") extends past point_step " + std::to_string(point_step));
  }
  const PointFieldRoles roles = selectPointFields(fields);
  for (const auto& [index, name] :
       {std::pair{roles.x, "x"}, std::pair{roles.y, "y"}, std::pair{roles.z, "z"}}) {
    if (index < 0)
      throw Error(source + ": point cloud has no field '" + name + "' (x, y and z are required)");
    if (!isFloatType(fields[index].datatype))
      throw Error(source + ": point field '" + name + "' has datatype " +
                  pointFieldTypeName(fields[index].datatype) + ", expected float32 or float64");
  }
  if (uint64_t{point_step} * width > row_step)
    throw Error(source + ": point_step " + std::to_string(point_step) + " x width " + std::to_string(width) +
                " exceeds row_step " + std::to_string(row_step));
  if (uint64_t{row_step} * height > data_size)
    throw Error(source + ": point data has " + std::to_string(data_size) + " bytes, expected row_step " +
                std::to_string(row_step) + " x height " + std::to_string(height) + " = " +
                std::to_string(uint64_t{row_step} * height));

  const bool swap = is_bigendian != kHostIsBigEndian;
  const PointFieldDesc& fx = fields[roles.x];
  const PointFieldDesc& fy = fields[roles.y];
  const PointFieldDesc& fz = fields[roles.z];
  const PointFieldDesc* fi = roles.intensity >= 0 ? &fields[roles.intensity] : nullptr;
  const PointFieldDesc* fr = roles.ring >= 0 ? &fields[roles.ring] : nullptr;
  const PointFieldDesc* ft = roles.time >= 0 ? &fields[roles.time] : nullptr;

  Scan scan;
  scan.has_ring = fr != nullptr;
  scan.has_time = ft != nullptr;
  scan.points.reserve(size_t{width} * height);
  std::vector<double> abs_times;
  if (ft) abs_times.reserve(size_t{width} * height);

  // Time interpretation, decided once per cloud (see header): unit scale and absolute/relative.
  bool time_decided = false;
  double time_scale = 1.0;
  bool time_absolute = false;

  size_t dropped = 0;
  for (uint32_t row = 0; row < height; ++row) {
    const uint8_t* row_ptr = data + size_t{row} * row_step;
    for (uint32_t col = 0; col < width; ++col) {
      const uint8_t* p = row_ptr + size_t{col} * point_step;
      const double x = loadAsDouble(p + fx.offset, fx.datatype, swap);
      const double y = loadAsDouble(p + fy.offset, fy.datatype, swap);
      const double z = loadAsDouble(p + fz.offset, fz.datatype, swap);
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
        ++dropped;
        continue;
      }
      LidarPoint pt;
      pt.x = static_cast<float>(x);
      pt.y = static_cast<float>(y);
      pt.z = static_cast<float>(z);
      if (!std::isfinite(pt.x) || !std::isfinite(pt.y) ||
          !std::isfinite(pt.z)) {  // float64 beyond float range
        ++dropped;
        continue;
      }
      if (fi) {
        const double v = loadAsDouble(p + fi->offset, fi->datatype, swap);
        pt.intensity = std::isfinite(v) ? static_cast<float>(v) : 0.0f;
      }
      if (fr) {
        const double v = loadAsDouble(p + fr->offset, fr->datatype, swap);
        pt.ring = std::isfinite(v) ? static_cast<uint16_t>(std::clamp(v, 0.0, 65535.0)) : 0;
      }
      if (ft) {
        const double raw = loadAsDouble(p + ft->offset, ft->datatype, swap);
        if (!std::isfinite(raw)) {
          ++dropped;
          continue;
        }
        if (!time_decided) {
          time_decided = true;
          const bool float_type = isFloatType(ft->datatype);
          time_scale = float_type ? 1.0 : 1e-9;
          if (float_type && std::abs(raw) > 1e12) time_scale = 1e-9;  // float nanoseconds (Livox)
          time_absolute = roles.time_kind == PointTimeKind::kAbsoluteSeconds ||
                          roles.time_kind == PointTimeKind::kAbsoluteNanoseconds ||
                          std::abs(raw * time_scale) > 1e6;  // epoch seconds in a "relative" field
        }
        const double t = raw * time_scale;
        abs_times.push_back(time_absolute ? t : header_stamp + t);
      }
      scan.points.push_back(pt);
    }
  }

  scan.stamp = header_stamp;
  if (ft && !abs_times.empty()) {
    scan.stamp = *std::min_element(abs_times.begin(), abs_times.end());
    for (size_t i = 0; i < scan.points.size(); ++i)
      scan.points[i].time = static_cast<float>(abs_times[i] - scan.stamp);
  }
  if (dropped_points) *dropped_points = dropped;
  return scan;
}

}  // namespace legslam::io
